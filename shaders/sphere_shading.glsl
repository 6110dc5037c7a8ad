// The spheres' shading, shared by the two ways of drawing them (prepended after lighting.glsl):
// sphere.frag (the impostors of the graphics pipeline) and sphere_shade.comp (the compute
// passes).
uniform int color_mode;  // 0 bond state (damage), 1 floe, 2 speed, 3 depth
uniform vec2 key_range;  // fixed range of the key across frames
uniform vec3 light_dir;  // view space, unit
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
// One ray's shading terms, added to `acc`: the colour of a point is base * (acc.x + acc.y *
// sun) + jam * acc.z, lit by the sun, darkened towards the silhouette (edges of floes stay
// legible, a cheap occlusion term) and, in a floe touching two legs or more (jamming), mixed
// with turquoise, strongest at the rim (an outline). Linear in these sums, so the mean of the
// samples' colours is the colour of their mean terms.
void add_terms(vec3 d, vec3 center, float radius, bool jammed, inout vec3 acc) {
  float b = dot(d, center), c = dot(center, center) - radius * radius;
  float t = b - sqrt(max(b * b - c, 0.0));
  vec3 n = (t * d - center) / radius;
  float diff = max(dot(n, light_dir), 0.0);
  // Clamped: where the ray meets the sphere head on, rounding can take dot(n, -d) past 1, and
  // pow of a negative base is undefined (NaN: a black dot at every sphere's centre).
  float rim = pow(clamp(1.0 - dot(n, -d), 0.0, 1.0), 3.0);
  float keep = (1.0 - 0.35 * rim) * (jammed ? 0.55 - 0.5 * rim : 1.0);
  acc += vec3(0.35 * keep, 0.65 * diff * keep, jammed ? 0.45 + 0.5 * rim : 0.0);
}
