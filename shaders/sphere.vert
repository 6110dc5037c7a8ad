// Sphere impostor: one camera-facing quad per particle (instanced), large enough to hold the
// sphere's silhouette; the fragment shader ray-casts the sphere. Prepended by the renderer:
// #version, sphere_bounds.glsl.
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
  // The quad at the sphere's front plane (z = c.z + r: no point of the sphere is nearer, so
  // the ray-cast depth is never less than the quad's), spanning the sphere's silhouette
  // exactly in x and y: the tangent slopes from the eye in the x-z and y-z planes (the
  // screen-space bounds of a perspective-projected sphere).
  float zq = c.z + r;
  vec2 sx, sy;
  vec3 p;
  if (zq < 0.0 && tangents(c.x, c.z, r, sx) && tangents(c.y, c.z, r, sy)) {
    vec2 k = 0.5 * (corner[gl_VertexID] + 1.0);  // 0 or 1 in each axis
    p = vec3(mix(sx.x, sx.y, k.x) * -zq, mix(sy.x, sy.y, k.y) * -zq, zq);
  } else {
    // The eye at or inside the sphere's reach: a quad pushed to the sphere's front and enlarged
    // so perspective never clips the disc.
    vec3 toward = normalize(-c.xyz);
    p = c.xyz + toward * r + vec3(corner[gl_VertexID] * r * 1.5, 0.0);
  }
  v_center = c.xyz;
  v_radius = r;
  v_quad = p;
  v_key = color_key;
  gl_Position = proj * vec4(p, 1.0);
}
