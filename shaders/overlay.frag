#version 450 core
in vec4 v_rgba;
out vec4 frag;
void main() { frag = v_rgba; }
