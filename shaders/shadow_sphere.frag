#version 450 core
// Depth of the sphere's sunlit cap: parallel rays, so the height over the disc is exact.
in vec2 v_offset;
in float v_radius;
in float v_center_z;
uniform mat4 light_proj;
// The disc lies in the sphere's sunward plane, so the cap's depth is never nearer than the
// disc's: declared, this keeps early depth testing on while the shader writes the depth.
layout(depth_greater) out float gl_FragDepth;
void main() {
  float d2 = dot(v_offset, v_offset);
  if (d2 > v_radius * v_radius) discard;
  vec4 clip = light_proj * vec4(0.0, 0.0, v_center_z + sqrt(v_radius * v_radius - d2), 1.0);
  gl_FragDepth = clip.z * 0.5 + 0.5;
}
