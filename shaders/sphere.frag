// Ray-cast sphere with correct depth; colour from the particle's key and the colour mode.
// Multisampled frames run it once a pixel and antialias it analytically: the ray through each
// of the pixel's samples is cast, only the samples it hits are covered (gl_SampleMask), and
// the pixel's colour is the mean of the covered samples' shading (their normals: spheres a
// few pixels wide alias in their shading as much as at their silhouettes), which the resolve
// then weighs by the covered share, as sample shading would. The sun's shadow taps, the water
// and the depth are taken once, at the centre's ray (or the first covered sample's where that
// misses): they vary slowly across a pixel.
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
// One ray's shading terms, added to `acc`: the colour of a point is base * (acc.x + acc.y *
// sun) + jam * acc.z, lit by the sun, darkened towards the silhouette (edges of floes stay
// legible, a cheap occlusion term) and, in a floe touching two legs or more (jamming), mixed
// with turquoise, strongest at the rim (an outline). Linear in these sums, so the mean of the
// samples' colours is the colour of their mean terms.
void add_terms(vec3 d, float b, float c, inout vec3 acc) {
  float t = b - sqrt(max(b * b - c, 0.0));
  vec3 n = (t * d - v_center) / v_radius;
  float diff = max(dot(n, light_dir), 0.0);
  // Clamped: where the ray meets the sphere head on, rounding can take dot(n, -d) past 1, and
  // pow of a negative base is undefined (NaN: a black dot at every sphere's centre).
  float rim = pow(clamp(1.0 - dot(n, -d), 0.0, 1.0), 3.0);
  float keep = (1.0 - 0.35 * rim) * (v_jammed == 1 ? 0.55 - 0.5 * rim : 1.0);
  acc += vec3(0.35 * keep, 0.65 * diff * keep, v_jammed == 1 ? 0.45 + 0.5 * rim : 0.0);
}
void main() {
  vec3 d = normalize(v_quad);
  float b = dot(d, v_center);
  float c = dot(v_center, v_center) - v_radius * v_radius;
  float disc = b * b - c;
  vec3 acc = vec3(0.0);
  float covered = 1.0;
  if (gl_NumSamples > 1) {
    int mask = 0;
    vec3 first = d;
    for (int i = gl_NumSamples - 1; i >= 0; --i) {
      vec3 ds = normalize(interpolateAtSample(v_quad, i));
      float bs = dot(ds, v_center);
      if (bs * bs - c >= 0.0) {
        mask |= 1 << i;
        first = ds;
        add_terms(ds, bs, c, acc);
      }
    }
    if (mask == 0) discard;
    gl_SampleMask[0] = mask;
    covered = float(bitCount(mask));
    if (disc < 0.0) {  // the centre's ray misses: the depth and shadow at a covered sample's
      d = first;
      b = dot(d, v_center);
      disc = max(b * b - c, 0.0);
    }
  } else {
    if (disc < 0.0) discard;
    add_terms(d, b, c, acc);
  }
  vec3 p = (b - sqrt(disc)) * d;
  vec4 clip = proj * vec4(p, 1.0);
  gl_FragDepth = clip.z / clip.w * 0.5 + 0.5;
  float u = (v_key - key_range.x) / max(key_range.y - key_range.x, 1e-9);
  vec3 base = color_mode == 1 ? hash_color(v_key) : ramp(u);
  acc /= covered;
  vec3 col = base * (acc.x + acc.y * sunlight(p, 0.002)) + vec3(0.0, 0.85, 0.75) * acc.z;
  col = through_water(col, p);
  frag = vec4(col, 1.0);
}
