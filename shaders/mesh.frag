// Legs and seabed: flat shading from screen-space derivatives (no normals stored), the sun's
// shadow, and the tint of the water above.
in vec3 v_view;
uniform vec4 color;
uniform vec3 light_dir;
out vec4 frag;
void main() {
  vec3 n = normalize(cross(dFdx(v_view), dFdy(v_view)));
  float diff = abs(dot(n, light_dir));
  vec3 col = color.rgb * (0.4 + 0.6 * diff * sunlight(v_view, 0.003));
  frag = vec4(through_water(col, v_view), color.a);
}
