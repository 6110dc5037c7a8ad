// The water's surface drawn by the graphics pipeline over the spheres' impostors (the raster
// way, render.spheres): lighting.glsl's water_surface, blended premultiplied over what the lit
// shaders tinted beneath it. Prepended by the renderer: #version, lighting.glsl.
in vec3 v_view;
uniform mat4 view;
uniform vec3 light_dir;  // view space, unit
out vec4 frag;
void main() { frag = water_surface(normalize(v_view), normalize(mat3(view) * vec3(0.0, 0.0, 1.0)), light_dir); }
