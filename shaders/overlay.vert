#version 450 core
// Overlay geometry (text quads, chart lines, legend) in pixel coordinates.
layout(location = 0) in vec2 px;
layout(location = 1) in vec4 rgba;
uniform vec2 viewport;
out vec4 v_rgba;
void main() {
  v_rgba = rgba;
  gl_Position = vec4(px.x / viewport.x * 2.0 - 1.0, 1.0 - px.y / viewport.y * 2.0, 0.0, 1.0);
}
