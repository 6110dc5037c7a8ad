// The spheres of one view, ray-cast by compute instead of the graphics pipeline: the H100 and
// the H200 run vertex and fragment shaders on few of their SMs, and on them the instanced
// impostor quads took 6.8 ms of the 1080p truss frame at four samples (2026-12-24, H200). One
// invocation a sphere walks the pixels of its silhouette's bounding box and casts the ray
// through each sample of each (the multisampled framebuffer's own sample positions):
//   pass 0: the nearest depth of each sample (atomicMin on the window depth's bits, which for
//           depths in [0, 1] order as the floats do), over the depth the legs, seabed and
//           bonds left (sphere_clear.comp);
//   pass 1: which sphere lies at that depth (the last to write of spheres at equal depth).
// sphere_shade.comp then shades each pixel from these. The projection is the renderer's
// symmetric perspective: x_ndc = proj[0][0] x / -z, y_ndc = proj[1][1] y / -z.
// Prepended by the renderer: #version, SAMPLES (the samples a pixel), sphere_bounds.glsl.
layout(local_size_x = 64) in;
layout(std430, binding = 0) readonly buffer Positions { vec4 pos_radius[]; };  // negative radius: jammed
layout(std430, binding = 1) buffer Depth { uint depth_bits[]; };               // a sample's nearest depth
layout(std430, binding = 2) buffer Nearest { uint nearest[]; };                // its sphere, or none
uniform mat4 view;
uniform mat4 proj;
uniform ivec4 viewport;  // x, y, width, height in the frame's pixels
uniform int frame_width;
uniform vec2 sample_pos[SAMPLES];  // within the pixel, [0, 1)
uniform uint count;
uniform int pass;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  const vec4 pr = pos_radius[i];
  const vec3 c = (view * vec4(pr.xyz, 1.0)).xyz;
  const float r = abs(pr.w);
  vec2 sx, sy;
  // A sphere that reaches the eye's plane is left out (the near plane is 0.5 m; no view of
  // the presets comes so close to the ice).
  if (c.z + r >= 0.0 || !tangents(c.x, c.z, r, sx) || !tangents(c.y, c.z, r, sy)) return;
  // The silhouette's bounds in the frame's pixels, clamped to the viewport.
  const vec2 lo = vec2(viewport.xy) + (vec2(proj[0][0] * sx.x, proj[1][1] * sy.x) * 0.5 + 0.5) * vec2(viewport.zw);
  const vec2 hi = vec2(viewport.xy) + (vec2(proj[0][0] * sx.y, proj[1][1] * sy.y) * 0.5 + 0.5) * vec2(viewport.zw);
  const ivec2 a = max(ivec2(floor(lo)), viewport.xy);
  const ivec2 b = min(ivec2(ceil(hi)), viewport.xy + viewport.zw) - 1;
  const float cc = dot(c, c) - r * r;
  const vec2 to_ray = vec2(1.0 / proj[0][0], 1.0 / proj[1][1]);
  for (int y = a.y; y <= b.y; ++y)
    for (int x = a.x; x <= b.x; ++x)
      for (int s = 0; s < SAMPLES; ++s) {
        const vec2 ndc = (vec2(x, y) + sample_pos[s] - vec2(viewport.xy)) / vec2(viewport.zw) * 2.0 - 1.0;
        const vec3 d = normalize(vec3(ndc * to_ray, -1.0));
        const float bd = dot(d, c), disc = bd * bd - cc;
        if (disc < 0.0) continue;
        const vec3 p = (bd - sqrt(disc)) * d;
        const float depth = (proj[2][2] * p.z + proj[3][2]) / -p.z * 0.5 + 0.5;
        if (depth < 0.0 || depth > 1.0) continue;
        const uint k = uint((y * frame_width + x) * SAMPLES + s);
        if (pass == 0)
          atomicMin(depth_bits[k], floatBitsToUint(depth));
        else if (floatBitsToUint(depth) == depth_bits[k])
          nearest[k] = i;
      }
}
