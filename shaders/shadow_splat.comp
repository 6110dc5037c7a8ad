// The spheres in the sun's shadow map by compute, where the spheres of the views are (the
// graphics pipeline drew them as one disc a sphere, shadow_sphere.vert and .frag, and on the
// H100 and H200 that took 2.7 ms of the 1080p truss frame and 7.6 ms at 4K). One invocation a
// sphere walks the texels whose centres lie on its disc facing the sun and keeps, with
// atomicMin on the float bits (depths in [0, 1] order as their bits do), the depth of its sunlit
// cap there: the parallel rays of the orthographic projection give it exactly, as the disc's
// fragment shader does. Prepended by the renderer: #version.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Positions { vec4 pos_radius[]; };  // negative radius: jammed
layout(std430, binding = 4) buffer ShadowDepth { uint shadow_bits[]; };
uniform mat4 light_view;
uniform mat4 light_proj;  // orthographic: ndc = diagonal x + offset on each axis
uniform int shadow_size;
uniform uint count;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  const vec4 pr = pos_radius[i];
  const vec3 c = (light_view * vec4(pr.xyz, 1.0)).xyz;
  const float r = abs(pr.w);
  // The cap's top, as the rasteriser would clip the disc drawn at c.z + r.
  const float top = light_proj[2][2] * (c.z + r) + light_proj[3][2];
  if (top < -1.0 || top > 1.0) return;
  const vec2 scale = vec2(light_proj[0][0], light_proj[1][1]), offset = vec2(light_proj[3][0], light_proj[3][1]);
  const float n = float(shadow_size);
  // Texel centres (k + 0.5) / n of the window inside the disc's bounds.
  const vec2 lo = ((c.xy - r) * scale + offset) * 0.5 + 0.5, hi = ((c.xy + r) * scale + offset) * 0.5 + 0.5;
  const vec2 a_ = ceil(min(lo, hi) * n - 0.5), b_ = floor(max(lo, hi) * n - 0.5);
  const ivec2 a = max(ivec2(a_), ivec2(0)), b = min(ivec2(b_), ivec2(shadow_size - 1));
  for (int y = a.y; y <= b.y; ++y)
    for (int x = a.x; x <= b.x; ++x) {
      const vec2 ndc = (vec2(x, y) + 0.5) / n * 2.0 - 1.0;
      const vec2 o = (ndc - offset) / scale - c.xy;
      const float d2 = dot(o, o);
      if (d2 > r * r) continue;
      const float z = light_proj[2][2] * (c.z + sqrt(r * r - d2)) + light_proj[3][2];
      atomicMin(shadow_bits[y * shadow_size + x], floatBitsToUint(clamp(z * 0.5 + 0.5, 0.0, 1.0)));
    }
}
