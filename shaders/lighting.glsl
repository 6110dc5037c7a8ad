// Shared by the lit shaders (prepended after the #version line): the sun's shadow map and
// the tint of what lies under the water, both in terms of a view-space point. With
// SHADOW_BUFFER defined (the spheres by compute) the shadow map is the buffer that
// shadow_clear.comp and shadow_splat.comp fill; else the depth texture the graphics pipeline
// draws.
uniform mat4 view_inv;          // view space -> scene space (relative to the origin)
uniform mat4 light_from_view;   // view space -> the sun's clip space (orthographic)
#ifdef SHADOW_BUFFER
// The spheres' compute passes keep the sun's depth in a buffer (shadow_splat.comp): float bits,
// one word a texel, row by row, compared here as the depth texture is compared on lookup.
layout(std430, binding = 4) readonly buffer ShadowDepth { uint shadow_bits[]; };
uniform int shadow_size;
#else
uniform sampler2DShadow shadow_map;
#endif
uniform bool shadows;           // depth cues on
uniform float water_level;      // scene z of the surface
uniform vec3 water_color;

// Fraction of the sun's light reaching a view-space point: 3 x 3 percentage-closer taps.
float sunlight(vec3 p_view, float bias) {
  if (!shadows) return 1.0;
  vec3 l = (light_from_view * vec4(p_view, 1.0)).xyz * 0.5 + 0.5;
  if (any(lessThan(l, vec3(0.0))) || any(greaterThan(l, vec3(1.0)))) return 1.0;
#ifdef SHADOW_BUFFER
  // The same nine taps, each the bilinear weighting of a 2 x 2 comparison (the depth texture's
  // linear filter, clamped at its edges), one texel apart: together they weigh a 4 x 4 block
  // of texels by (1 - f, 1, 1, f) along each axis.
  const vec2 t = l.xy * float(shadow_size) - 0.5;
  const vec2 f = t - floor(t);
  const ivec2 base = ivec2(floor(t)) - 1;
  const float wx[4] = float[](1.0 - f.x, 1.0, 1.0, f.x), wy[4] = float[](1.0 - f.y, 1.0, 1.0, f.y);
  const float ref = l.z - bias;
  float lit = 0.0;
  for (int j = 0; j < 4; ++j) {
    const int row = clamp(base.y + j, 0, shadow_size - 1) * shadow_size;
    float along = 0.0;
    for (int i = 0; i < 4; ++i)
      along += wx[i] * float(ref <= uintBitsToFloat(shadow_bits[row + clamp(base.x + i, 0, shadow_size - 1)]));
    lit += wy[j] * along;
  }
  return lit / 9.0;
#else
  vec2 texel = 1.0 / vec2(textureSize(shadow_map, 0));
  float lit = 0.0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) lit += textureLod(shadow_map, vec3(l.xy + vec2(i, j) * texel, l.z - bias), 0.0);
  return lit / 9.0;
#endif
}

// A surface colour as seen through the water between it and the eye: Beer-Lambert-like
// fading towards the water colour over the path's length below the surface, 1/e in 1.5 m (a
// legibility choice, not an optical property: 0.5 m ice reads as half under water).
vec3 through_water(vec3 col, vec3 p_view) {
  if (!shadows) return col;
  vec3 p = (view_inv * vec4(p_view, 1.0)).xyz, e = (view_inv * vec4(0.0, 0.0, 0.0, 1.0)).xyz;
  float lo = min(p.z, e.z), hi = max(p.z, e.z);
  float below = hi - lo < 1e-6 ? float(lo < water_level) : clamp((water_level - lo) / (hi - lo), 0.0, 1.0);
  float path = below * length(e - p);
  return mix(water_color, col, exp(-path / 1.5));
}

// The water's surface seen along the view-space unit ray d, the surface's normal n: the sky
// reflected by Fresnel's law (Schlick, F0 = 0.02) with the sun's glint (light l), over a faint
// base tint so the surface reads at steep views; without depth cues a flat tint. Premultiplied
// alpha.
vec4 water_surface(vec3 d, vec3 n, vec3 l) {
  if (!shadows) return vec4(vec3(0.10, 0.30, 0.55) * (0.4 + 0.6 * abs(dot(n, l))) * 0.55, 0.55);
  float c = clamp(dot(-d, n), 0.0, 1.0);
  float fresnel = 0.02 + 0.98 * pow(1.0 - c, 5.0);
  vec3 r = reflect(d, n);
  float up = clamp(dot(r, n), 0.0, 1.0);
  vec3 sky = mix(vec3(0.80, 0.86, 0.92), vec3(0.45, 0.60, 0.80), up);
  float glint = 0.6 * pow(max(dot(r, l), 0.0), 300.0);
  return vec4(water_color * 0.12 + sky * fresnel + vec3(glint), clamp(0.12 + fresnel, 0.0, 1.0));
}
