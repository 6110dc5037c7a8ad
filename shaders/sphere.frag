// Ray-cast sphere impostor with correct depth (the raster way, render.spheres; the compute
// passes are the other): colour from the particle's key and the colour mode. Multisampled
// frames run it once a pixel and antialias it analytically: the ray through each of the
// pixel's samples is cast, only the samples it hits are covered (gl_SampleMask), and the
// pixel's colour is the mean of the covered samples' shading terms (sphere_shading.glsl),
// which the resolve then weighs by the covered share, as sample shading would. The sun's
// shadow taps, the water and the depth are taken once, at the centre's ray (or the first
// covered sample's where that misses): they vary slowly across a pixel.
// Prepended by the renderer: #version, lighting.glsl, sphere_shading.glsl.
in vec3 v_center;
in float v_radius;
in vec3 v_quad;
in float v_key;
flat in int v_jammed;
uniform mat4 proj;
layout(depth_greater) out float gl_FragDepth;
out vec4 frag;

void main() {
  vec3 d = normalize(v_quad);
  float b = dot(d, v_center);
  float c = dot(v_center, v_center) - v_radius * v_radius;
  float disc = b * b - c;
  vec3 acc = vec3(0.0);
  float covered = 1.0;
  const bool jammed = v_jammed == 1;
  if (gl_NumSamples > 1) {
    int mask = 0;
    vec3 first = d;
    for (int i = gl_NumSamples - 1; i >= 0; --i) {
      vec3 ds = normalize(interpolateAtSample(v_quad, i));
      float bs = dot(ds, v_center);
      if (bs * bs - c >= 0.0) {
        mask |= 1 << i;
        first = ds;
        add_terms(ds, v_center, v_radius, jammed, acc);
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
    add_terms(d, v_center, v_radius, jammed, acc);
  }
  vec3 p = (b - sqrt(disc)) * d;
  vec4 clip = proj * vec4(p, 1.0);
  gl_FragDepth = clip.z / clip.w * 0.5 + 0.5;
  float u = (v_key - key_range.x) / max(key_range.y - key_range.x, 1e-9);
  vec3 base = color_mode == 1 ? hash_color(v_key) : ramp(u);
  acc /= covered;
  vec3 col = base * (acc.x + acc.y * sunlight(p, 0.002)) + vec3(0.0, 0.85, 0.75) * acc.z;
  frag = vec4(through_water(col, p), 1.0);
}
