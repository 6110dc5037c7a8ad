#version 450 core
// Bonds as lines between particle centres. Line b's two vertices are 2b and 2b + 1: each
// pulls its particle from the bond's index pair and the particle position buffer (both
// buffer textures). A bond whose particles still touch (centre distance at most the sum of
// the radii) lies inside the two spheres, every point of it within a radius of one centre,
// so the spheres hide it: it is culled (both vertices outside the clip volume), as is a
// broken bond past its fade. The sum is taken 1% longer: a gap of a hundredth of a diameter
// (2.5 mm on the paper's 0.25 m spheres) shows no line a pixel wide, and an intact bond's
// strain is far smaller (it breaks near 0.1%), so no rounding of a resting bond draws it.
// Only bonds across a gap (in practice, just broken ones whose particles parted) are drawn.
uniform usamplerBuffer bond_pairs;  // RG32UI: the two particle indices of bond b
uniform samplerBuffer positions;    // RGBA32F: centre (relative to the scene origin), radius (negative: jammed)
uniform samplerBuffer bond_state;   // as in bond.frag
uniform float frame;
uniform float fade_frames;
uniform mat4 view;
uniform mat4 proj;
void main() {
  const int b = gl_VertexID >> 1;
  const uvec2 pair = texelFetch(bond_pairs, b).rg;
  const vec4 p = texelFetch(positions, int(pair.x)), q = texelFetch(positions, int(pair.y));
  const float v = texelFetch(bond_state, b).r;
  const bool hidden = distance(p.xyz, q.xyz) <= 1.01 * (abs(p.w) + abs(q.w));
  const bool faded = v >= 2.0 && frame - (v - 2.0) > fade_frames;
  if (hidden || faded) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume in x, y and z: the line is clipped away
    return;
  }
  gl_Position = proj * view * vec4(((gl_VertexID & 1) == 0 ? p : q).xyz, 1.0);
}
