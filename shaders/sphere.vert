#version 450 core
// Sphere impostor: one camera-facing quad per particle (instanced), large enough to hold the
// sphere's silhouette; the fragment shader ray-casts the sphere.
layout(location = 0) in vec4 pos_radius;  // per instance: centre (relative to the scene origin), radius
layout(location = 1) in float color_key;  // per instance
uniform mat4 view;
uniform mat4 proj;
out vec3 v_center;   // view space
out float v_radius;
out vec3 v_quad;     // view-space position of this quad corner
out float v_key;
flat out int v_jammed;  // a negative radius: its floe touches two legs or more
void main() {
  const vec2 corner[4] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(-1, 1), vec2(1, 1));
  vec4 c = view * vec4(pos_radius.xyz, 1.0);
  float r = abs(pos_radius.w);
  v_jammed = pos_radius.w < 0.0 ? 1 : 0;
  // Push the quad to the sphere's front and enlarge it so perspective never clips the disc.
  vec3 toward = normalize(-c.xyz);
  vec3 p = c.xyz + toward * r + vec3(corner[gl_VertexID] * r * 1.5, 0.0);
  v_center = c.xyz;
  v_radius = r;
  v_quad = p;
  v_key = color_key;
  gl_Position = proj * vec4(p, 1.0);
}
