#version 450 core
// Bonds as lines between particle centres, drawn from the particle position buffer with the
// bond index pairs as elements.
layout(location = 0) in vec4 pos_radius;
uniform mat4 view;
uniform mat4 proj;
void main() {
  gl_Position = proj * view * vec4(pos_radius.xyz, 1.0);
}
