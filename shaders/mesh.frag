#version 450 core
// Flat shading from screen-space derivatives (no normals stored); alpha for the water.
in vec3 v_view;
uniform vec4 color;
uniform vec3 light_dir;
out vec4 frag;
void main() {
  vec3 n = normalize(cross(dFdx(v_view), dFdy(v_view)));
  float diff = abs(dot(n, light_dir));
  frag = vec4(color.rgb * (0.4 + 0.6 * diff), color.a);
}
