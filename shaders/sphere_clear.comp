// Before the spheres of a frame (sphere_splat.comp): each sample's nearest depth starts at the
// depth the graphics pipeline left there (seabed, legs, bonds' lines; 1 where nothing), and no
// sphere. Prepended by the renderer: #version, MULTISAMPLED where the frame has samples, and
// SAMPLES (the samples a pixel).
layout(local_size_x = 8, local_size_y = 8) in;
#if MULTISAMPLED
uniform sampler2DMS scene_depth;
#else
uniform sampler2D scene_depth;
#endif
layout(std430, binding = 1) writeonly buffer Depth { uint depth_bits[]; };
layout(std430, binding = 2) writeonly buffer Nearest { uint nearest[]; };
uniform ivec2 frame_size;
void main() {
  const ivec2 px = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(px, frame_size))) return;
  for (int s = 0; s < SAMPLES; ++s) {
    const uint k = uint((px.y * frame_size.x + px.x) * SAMPLES + s);
#if MULTISAMPLED
    depth_bits[k] = floatBitsToUint(texelFetch(scene_depth, px, s).r);
#else
    depth_bits[k] = floatBitsToUint(texelFetch(scene_depth, px, 0).r);
#endif
    nearest[k] = 0xffffffffu;
  }
}
