// Before the spheres' shadow (shadow_splat.comp): each texel of the sun's depth starts at the
// depth the graphics pipeline left in the shadow map (the legs; 1 where nothing), as float
// bits, row by row. Prepended by the renderer: #version.
layout(local_size_x = 8, local_size_y = 8) in;
uniform sampler2D mesh_depth;  // the shadow map's depth texture, read without comparison
layout(std430, binding = 4) writeonly buffer ShadowDepth { uint shadow_bits[]; };
uniform int shadow_size;
void main() {
  const ivec2 t = ivec2(gl_GlobalInvocationID.xy);
  if (any(greaterThanEqual(t, ivec2(shadow_size)))) return;
  shadow_bits[t.y * shadow_size + t.x] = floatBitsToUint(texelFetch(mesh_depth, t, 0).r);
}
