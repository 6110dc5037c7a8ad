#version 450 core
// Leg meshes, water surface and seabed: positions relative to the scene origin.
layout(location = 0) in vec3 pos;
uniform mat4 view;
uniform mat4 proj;
out vec3 v_view;
void main() {
  vec4 p = view * vec4(pos, 1.0);
  v_view = p.xyz;
  gl_Position = proj * p;
}
