// One view's pixels, once the spheres' depth and nearest sphere are known for each sample
// (sphere_splat.comp): a sample that a sphere holds is shaded as that sphere, the others keep
// what the graphics pipeline drew there (seabed, legs, bonds' lines, the sky); the water's
// surface is laid over the samples that lie below it; the samples' mean is the pixel, written
// to the frame that the overlay is then drawn on. A sphere is shaded once a pixel: the mean
// of its covered samples' terms (their normals: spheres a few pixels wide alias in their
// shading as much as at their silhouettes), with the sun's shadow taps and the water's tint
// at the pixel centre's ray (or the first covered sample's where that misses): they vary
// slowly across a pixel. The water's colour is taken once a pixel too, at its centre's ray.
// Prepended by the renderer: #version, MULTISAMPLED where the frame has samples, SAMPLES (the
// samples a pixel: the loops unroll and the arrays below stay in registers), lighting.glsl and
// sphere_shading.glsl.
layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, binding = 0) readonly buffer Positions { vec4 pos_radius[]; };  // negative radius: jammed
layout(std430, binding = 1) readonly buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) readonly buffer Nearest { uint nearest[]; };
layout(std430, binding = 3) readonly buffer Keys { float color_key[]; };
#if MULTISAMPLED
uniform sampler2DMS scene_color;
#else
uniform sampler2D scene_color;
#endif
layout(rgba8, binding = 0) uniform writeonly image2D frame_out;
uniform mat4 view;
uniform mat4 proj;
uniform ivec4 viewport;  // x, y, width, height in the frame's pixels
uniform int frame_width;
uniform vec2 sample_pos[SAMPLES];
uniform vec4 water_rect;  // the water quad's extent in the scene (x0, y0, x1, y1)

vec3 ray(vec2 window) {  // view-space unit direction through a point of the frame's pixels
  vec2 ndc = (window - vec2(viewport.xy)) / vec2(viewport.zw) * 2.0 - 1.0;
  return normalize(vec3(ndc / vec2(proj[0][0], proj[1][1]), -1.0));
}
float window_depth(vec3 p) { return (proj[2][2] * p.z + proj[3][2]) / -p.z * 0.5 + 0.5; }

void main() {
  const ivec2 px = viewport.xy + ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, viewport.xy + viewport.zw))) return;
  const uint base_k = uint((px.y * frame_width + px.x) * SAMPLES);
  vec3 col[SAMPLES];
  uint id[SAMPLES];
  for (int s = 0; s < SAMPLES; ++s) {
    id[s] = nearest[base_k + s];
#if MULTISAMPLED
    col[s] = texelFetch(scene_color, px, s).rgb;
#else
    col[s] = texelFetch(scene_color, px, 0).rgb;
#endif
  }
  const vec3 center_ray = ray(vec2(px) + 0.5);
  // The spheres, each once.
  for (int s = 0; s < SAMPLES; ++s) {
    const uint i = id[s];
    if (i >= 0xfffffffeu) continue;  // no sphere, or one shaded already
    const vec4 pr = pos_radius[i];
    const vec3 c = (view * vec4(pr.xyz, 1.0)).xyz;
    const float r = abs(pr.w);
    const bool jammed = pr.w < 0.0;
    vec3 acc = vec3(0.0);
    float covered = 0.0;
    for (int t = s; t < SAMPLES; ++t)
      if (id[t] == i) {
        add_terms(ray(vec2(px) + sample_pos[t]), c, r, jammed, acc);
        covered += 1.0;
      }
    vec3 d = center_ray;
    float b = dot(d, c), disc = b * b - (dot(c, c) - r * r);
    if (disc < 0.0) {  // the centre's ray misses: the shadow and the water at sample s's
      d = ray(vec2(px) + sample_pos[s]);
      b = dot(d, c);
      disc = max(b * b - (dot(c, c) - r * r), 0.0);
    }
    const vec3 p = (b - sqrt(disc)) * d;
    const float u = (color_key[i] - key_range.x) / max(key_range.y - key_range.x, 1e-9);
    const vec3 base = color_mode == 1 ? hash_color(color_key[i]) : ramp(u);
    acc /= covered;
    vec3 shaded = base * (acc.x + acc.y * sunlight(p, 0.002)) + vec3(0.0, 0.85, 0.75) * acc.z;
    shaded = clamp(through_water(shaded, p), 0.0, 1.0);
    for (int t = s; t < SAMPLES; ++t)
      if (id[t] == i) {
        col[t] = shaded;
        id[t] = 0xfffffffeu;  // done
      }
  }
  // The water's surface over the samples below it: the plane z = water_level within the
  // quad's extent, its colour (the sky by Fresnel's law, premultiplied; a flat tint without depth cues)
  // from the pixel centre's ray, its depth each sample's own.
  const vec3 n = normalize(mat3(view) * vec3(0.0, 0.0, 1.0));
  const vec3 q0 = (view * vec4(0.0, 0.0, water_level, 1.0)).xyz;
  const vec4 water = water_surface(center_ray, n, light_dir);  // premultiplied
  vec3 sum = vec3(0.0);
  for (int s = 0; s < SAMPLES; ++s) {
    const vec3 d = ray(vec2(px) + sample_pos[s]);
    const float dn = dot(d, n);
    if (abs(dn) > 1e-6) {
      const float tw = dot(q0, n) / dn;
      const vec3 pw = tw * d;
      const vec3 ps = (view_inv * vec4(pw, 1.0)).xyz;
      const float zw = window_depth(pw);
      if (tw > 0.0 && zw >= 0.0 && zw < uintBitsToFloat(depth_bits[base_k + s]) && ps.x >= water_rect.x &&
          ps.y >= water_rect.y && ps.x <= water_rect.z && ps.y <= water_rect.w)
        col[s] = clamp(water.rgb + col[s] * (1.0 - water.a), 0.0, 1.0);
    }
    sum += col[s];
  }
  imageStore(frame_out, px, vec4(sum / float(SAMPLES), 1.0));
}
