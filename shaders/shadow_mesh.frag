#version 450 core
// The legs' depth in the sun's shadow map (no colour).
void main() {}
