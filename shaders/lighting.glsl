// Shared by the lit shaders (prepended after the #version line): the sun's shadow map and
// the tint of what lies under the water, both in terms of a view-space point.
uniform mat4 view_inv;          // view space -> scene space (relative to the origin)
uniform mat4 light_from_view;   // view space -> the sun's clip space (orthographic)
uniform sampler2DShadow shadow_map;
uniform bool shadows;           // depth cues on
uniform float water_level;      // scene z of the surface
uniform vec3 water_color;

// Fraction of the sun's light reaching a view-space point: 3 x 3 percentage-closer taps.
float sunlight(vec3 p_view, float bias) {
  if (!shadows) return 1.0;
  vec3 l = (light_from_view * vec4(p_view, 1.0)).xyz * 0.5 + 0.5;
  if (any(lessThan(l, vec3(0.0))) || any(greaterThan(l, vec3(1.0)))) return 1.0;
  vec2 texel = 1.0 / vec2(textureSize(shadow_map, 0));
  float lit = 0.0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) lit += textureLod(shadow_map, vec3(l.xy + vec2(i, j) * texel, l.z - bias), 0.0);
  return lit / 9.0;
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
