#version 450 core
// The water surface: the sky reflected by Fresnel's law (Schlick, F0 = 0.02) with the sun's
// glint, over what lies beneath (tinted by its own shader, see lighting.glsl); a faint base
// tint so the surface reads at steep views. Premultiplied alpha.
in vec3 v_view;
uniform mat4 view;
uniform vec3 light_dir;  // view space, unit
uniform vec3 water_color;
out vec4 frag;
void main() {
  vec3 n = normalize(mat3(view) * vec3(0.0, 0.0, 1.0));
  vec3 d = normalize(v_view);
  float c = clamp(dot(-d, n), 0.0, 1.0);
  float fresnel = 0.02 + 0.98 * pow(1.0 - c, 5.0);
  vec3 r = reflect(d, n);
  float up = clamp(dot(r, n), 0.0, 1.0);
  vec3 sky = mix(vec3(0.80, 0.86, 0.92), vec3(0.45, 0.60, 0.80), up);
  float glint = 0.6 * pow(max(dot(r, light_dir), 0.0), 300.0);
  float a = clamp(0.12 + fresnel, 0.0, 1.0);
  frag = vec4(water_color * 0.12 + sky * fresnel + vec3(glint), a);
}
