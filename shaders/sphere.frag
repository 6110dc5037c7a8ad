// Ray-cast sphere with correct depth; colour from the particle's key and the colour mode.
// Multisampled frames run it once a sample (sample shading), so the silhouettes and the
// shading of spheres a few pixels wide are both antialiased.
in vec3 v_center;
in float v_radius;
in vec3 v_quad;
in float v_key;
flat in int v_jammed;
uniform mat4 proj;
uniform int color_mode;  // 0 bond state (damage), 1 floe, 2 speed, 3 depth
uniform vec2 key_range;  // fixed range of the key across frames
uniform vec3 light_dir;  // view space, unit
layout(depth_greater) out float gl_FragDepth;
out vec4 frag;

vec3 ramp(float t) {  // intact white-blue ice -> yellow -> red (damage), or a cool-warm ramp
  t = clamp(t, 0.0, 1.0);
  vec3 a = vec3(0.86, 0.92, 0.97), b = vec3(0.98, 0.80, 0.25), c = vec3(0.85, 0.12, 0.10);
  return t < 0.5 ? mix(a, b, t * 2.0) : mix(b, c, t * 2.0 - 1.0);
}
vec3 hash_color(float id) {
  float h = fract(sin(id * 12.9898) * 43758.5453);
  vec3 k = vec3(1.0, 2.0 / 3.0, 1.0 / 3.0);
  vec3 p = abs(fract(vec3(h) + k) * 6.0 - 3.0);
  return mix(vec3(1.0), clamp(p - 1.0, 0.0, 1.0), 0.55) * 0.95;
}
void main() {
  vec3 d = normalize(v_quad);
  float b = dot(d, v_center);
  float c = dot(v_center, v_center) - v_radius * v_radius;
  float disc = b * b - c;
  if (disc < 0.0) discard;
  float t = b - sqrt(disc);
  vec3 p = t * d;
  vec3 n = (p - v_center) / v_radius;
  vec4 clip = proj * vec4(p, 1.0);
  gl_FragDepth = clip.z / clip.w * 0.5 + 0.5;
  float u = (v_key - key_range.x) / max(key_range.y - key_range.x, 1e-9);
  vec3 base = color_mode == 1 ? hash_color(v_key) : ramp(u);
  float diff = max(dot(n, light_dir), 0.0);
  float rim = pow(1.0 - max(dot(n, -d), 0.0), 3.0);
  // Darken towards the silhouette: edges of floes stay legible (a cheap occlusion term).
  vec3 col = base * (0.35 + 0.65 * diff * sunlight(p, 0.002)) * (1.0 - 0.35 * rim);
  // A floe touching two legs or more (jamming): turquoise, strongest at the rim (an outline).
  if (v_jammed == 1) col = mix(col, vec3(0.0, 0.85, 0.75), 0.45 + 0.5 * rim);
  col = through_water(col, p);
  frag = vec4(col, 1.0);
}
