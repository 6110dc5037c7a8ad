#include "render/renderer.h"

#include <epoxy/gl.h>
#include <stb/stb_easy_font.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "render/shaders_embedded.h"

namespace icedem::render {

ColorMode parse_color(const std::string& s) {
  if (s == "bond_state") return ColorMode::kBondState;
  if (s == "floe") return ColorMode::kFloe;
  if (s == "speed") return ColorMode::kSpeed;
  if (s == "depth") return ColorMode::kDepth;
  throw std::invalid_argument("unknown colour mode '" + s + "' (bond_state, floe, speed, depth)");
}

CameraPreset parse_camera(const std::string& s) {
  if (s == "top") return CameraPreset::kTop;
  if (s == "oblique") return CameraPreset::kOblique;
  if (s == "side") return CameraPreset::kSide;
  if (s == "leg") return CameraPreset::kLeg;
  if (s == "follow") return CameraPreset::kFollow;
  if (s == "path") return CameraPreset::kPath;
  if (s == "rear_legs") return CameraPreset::kRearLegs;
  throw std::invalid_argument("unknown camera '" + s + "' (top, oblique, side, leg, rear_legs, follow, path)");
}

Layout parse_layout(const std::string& s) {
  if (s == "single") return Layout::kSingle;
  if (s == "quad") return Layout::kQuad;
  throw std::invalid_argument("unknown layout '" + s + "' (single, quad)");
}

SphereDraw parse_sphere_draw(const std::string& s) {
  if (s == "auto") return SphereDraw::kAuto;
  if (s == "compute") return SphereDraw::kCompute;
  if (s == "raster") return SphereDraw::kRaster;
  throw std::invalid_argument("unknown way to draw the spheres '" + s + "' (auto, compute, raster)");
}

std::vector<Renderer::View> Renderer::views() const {
  const int W = s_.width, H = s_.height;
  if (s_.layout == Layout::kSingle) return {{s_.camera, 0, 0, W, H}};
  const int w = W / 2, h = H / 2;
  return {{CameraPreset::kTop, 0, H - h, w, h},
          {CameraPreset::kOblique, W - w, H - h, w, h},
          {CameraPreset::kSide, 0, 0, w, h},
          {CameraPreset::kRearLegs, W - w, 0, w, h}};
}

namespace {

GlObject compile(GLenum type, const char* src, const char* name) {
  GlObject s(GlKind::kShader, glCreateShader(type));
  const GLuint sh = s;
  glShaderSource(sh, 1, &src, nullptr);
  glCompileShader(sh);
  GLint ok = 0;
  glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(sh, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("shader ") + name + ": " + log);
  }
  return s;
}

// Links the shaders attached to `p`; throws with the log where linking fails.
GlObject linked(GlObject p, const char* name) {
  glLinkProgram(p);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("program ") + name + ": " + log);
  }
  return p;
}

// lighting.glsl's shadow map as the buffer the spheres' compute passes fill.
constexpr const char* kShadowBuffer = "#define SHADOW_BUFFER 1\n";

// A program; `lit`: the fragment shader (no #version line of its own) gets `defines`,
// lighting.glsl and then `more`.
GlObject program(const char* vs, const char* fs, const char* name, bool lit = false, const char* more = "",
                 const char* defines = "") {
  GlObject p = GlObject::make(GlKind::kProgram);
  const std::string frag =
      lit ? std::string("#version 450 core\n") + defines + shaders::lighting_glsl + more + fs : std::string(fs);
  const GlObject a = compile(GL_VERTEX_SHADER, vs, name), b = compile(GL_FRAGMENT_SHADER, frag.c_str(), name);
  glAttachShader(p, a);
  glAttachShader(p, b);
  return linked(std::move(p), name);  // the shaders go once linked
}

// A compute program (shaders/*.comp), after `prefix` (its #version and defines, for a shader
// without a #version line of its own).
GlObject compute_program(const char* cs, const char* name, const std::string& prefix = "") {
  GlObject p = GlObject::make(GlKind::kProgram);
  const std::string src = prefix + cs;
  const GlObject a = compile(GL_COMPUTE_SHADER, src.c_str(), name);
  glAttachShader(p, a);
  return linked(std::move(p), name);
}

struct V3 {
  float x, y, z;
};
V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 crs(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
V3 nrm(V3 a) {
  const float l = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
  return {a.x / l, a.y / l, a.z / l};
}
float dt3(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

void look_at(float m[16], V3 eye, V3 at, V3 up) {
  const V3 f = nrm(sub(at, eye)), s = nrm(crs(f, up)), u = crs(s, f);
  const float r[16] = {s.x, u.x, -f.x, 0, s.y,          u.y,          -f.y,        0,
                       s.z, u.z, -f.z, 0, -dt3(s, eye), -dt3(u, eye), dt3(f, eye), 1};
  std::memcpy(m, r, sizeof r);
}
void ortho(float m[16], float l, float r, float b, float t, float n, float f) {
  std::fill(m, m + 16, 0.f);
  m[0] = 2 / (r - l);
  m[5] = 2 / (t - b);
  m[10] = -2 / (f - n);
  m[12] = -(r + l) / (r - l);
  m[13] = -(t + b) / (t - b);
  m[14] = -(f + n) / (f - n);
  m[15] = 1;
}
// Inverse of a rigid view matrix (rotation R, translation t): R^T, -R^T t.
void inverse_rigid(const float m[16], float out[16]) {
  std::fill(out, out + 16, 0.f);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[4 * j + i] = m[4 * i + j];
  for (int i = 0; i < 3; ++i) out[12 + i] = -(out[i] * m[12] + out[4 + i] * m[13] + out[8 + i] * m[14]);
  out[15] = 1;
}
void multiply(const float a[16], const float b[16], float out[16]) {  // column-major a * b
  float r[16];
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) {
      float s = 0;
      for (int k = 0; k < 4; ++k) s += a[4 * k + row] * b[4 * c + k];
      r[4 * c + row] = s;
    }
  std::memcpy(out, r, sizeof r);
}

void perspective(float m[16], float fovy, float aspect, float znear, float zfar) {
  const float f = 1.0f / std::tan(0.5f * fovy);
  std::fill(m, m + 16, 0.f);
  m[0] = f / aspect;
  m[5] = f;
  m[10] = (zfar + znear) / (znear - zfar);
  m[11] = -1;
  m[14] = 2 * zfar * znear / (znear - zfar);
}

void check_gl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) {
    char b[64];
    std::snprintf(b, sizeof b, " (GL error 0x%04x)", e);
    throw std::runtime_error(std::string("OpenGL: ") + where + b);
  }
}

}  // namespace

Renderer::Renderer(const RenderSettings& s, const SceneFrame& scene, const MeshData& legs, std::size_t particles,
                   const std::vector<std::uint32_t>& bond_pairs)
    : s_(s), scene_(scene), n_(particles), nbonds_(bond_pairs.size() / 2), ntri_(legs.triangles.size() / 3) {
  if (s.width % 2 || s.height % 2) throw std::invalid_argument("frame width and height must be even");
  chart_fx_.resize(scene.legs.size());
  // The frame the overlay is drawn on and read back: a colour texture, which the spheres'
  // shading pass writes as an image (shaders/sphere_shade.comp).
  fbo_ = GlObject::make(GlKind::kFramebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  color_tex_ = GlObject::make(GlKind::kTexture);
  glBindTexture(GL_TEXTURE_2D, color_tex_);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA8, s.width, s.height);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, color_tex_, 0);
  depth_rb_ = GlObject::make(GlKind::kRenderbuffer);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, s.width, s.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("OpenGL: framebuffer incomplete");
  // Multisampling: the request capped by the context's limits for colour and depth textures
  // and by the eight samples the spheres' passes hold a pixel.
  if (s.samples < 1) throw std::invalid_argument("render samples must be at least 1");
  GLint max_samples = 1, max_depth = 1, max_color = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  glGetIntegerv(GL_MAX_DEPTH_TEXTURE_SAMPLES, &max_depth);
  glGetIntegerv(GL_MAX_COLOR_TEXTURE_SAMPLES, &max_color);
  samples_ = std::max(1, std::min({s.samples, 8, int(max_samples), int(max_depth), int(max_color)}));
  // The scene's framebuffer: what the graphics pipeline draws (seabed, legs, bonds' lines), in
  // textures the spheres' passes read, multisampled where samples_ > 1.
  scene_fbo_ = GlObject::make(GlKind::kFramebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, scene_fbo_);
  scene_color_tex_ = GlObject::make(GlKind::kTexture);
  scene_depth_tex_ = GlObject::make(GlKind::kTexture);
  const GLenum target = samples_ > 1 ? GL_TEXTURE_2D_MULTISAMPLE : GL_TEXTURE_2D;
  for (auto [tex, format] : {std::pair{GLuint(scene_color_tex_), GLenum(GL_RGBA8)},
                             std::pair{GLuint(scene_depth_tex_), GLenum(GL_DEPTH_COMPONENT32F)}}) {
    glBindTexture(target, tex);
    if (samples_ > 1) {
      glTexStorage2DMultisample(target, samples_, format, s.width, s.height, GL_TRUE);
    } else {
      glTexStorage2D(target, 1, format, s.width, s.height);
      glTexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
  }
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, target, scene_color_tex_, 0);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, target, scene_depth_tex_, 0);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("OpenGL: the scene's framebuffer (" + std::to_string(samples_) + " samples) incomplete");
  // The samples' positions in the pixel, as the rasteriser takes them: the spheres' rays go
  // through the same points, so their silhouettes meet the legs' edges sample for sample.
  for (int k = 0; k < samples_; ++k) {
    if (samples_ > 1) {
      glGetMultisamplefv(GL_SAMPLE_POSITION, static_cast<GLuint>(k), &sample_pos_[2 * k]);
    } else {
      sample_pos_[0] = sample_pos_[1] = 0.5f;
    }
  }
  // How the spheres are drawn (RenderSettings::spheres): kAuto takes the impostors on llvmpipe.
  {
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const bool mesa_cpu = renderer && std::strstr(renderer, "llvmpipe");
    compute_spheres_ = s.spheres == SphereDraw::kCompute || (s.spheres == SphereDraw::kAuto && !mesa_cpu);
  }
  // The spheres' passes: each sample's nearest depth and its sphere.
  if (compute_spheres_) {
    const std::size_t bytes = static_cast<std::size_t>(s.width) * s.height * samples_ * 4;
    GLint64 most = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &most);
    if (static_cast<std::size_t>(most) < bytes)
      throw std::runtime_error("OpenGL: this context's storage buffers hold " + std::to_string(most) +
                               " bytes; the spheres' passes need " + std::to_string(bytes) + " (" +
                               std::to_string(s.width) + "x" + std::to_string(s.height) + ", " +
                               std::to_string(samples_) + " samples): a smaller frame or fewer samples");
    for (GlObject* b : {&splat_depth_buf_, &splat_nearest_buf_}) {
      *b = GlObject::make(GlKind::kBuffer);
      glBindBuffer(GL_SHADER_STORAGE_BUFFER, *b);
      glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(bytes), nullptr, GL_DYNAMIC_COPY);
    }
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  }

  const std::string sampled = std::string("#version 450 core\n#define MULTISAMPLED ") + (samples_ > 1 ? "1" : "0") +
                              "\n#define SAMPLES " + std::to_string(samples_) + "\n";
  if (compute_spheres_) {
    prog_sphere_clear_ = compute_program(shaders::sphere_clear_comp, "sphere clear", sampled);
    prog_sphere_splat_ =
        compute_program(shaders::sphere_splat_comp, "sphere splat", sampled + shaders::sphere_bounds_glsl);
    prog_sphere_shade_ =
        compute_program(shaders::sphere_shade_comp, "sphere shade",
                        sampled + kShadowBuffer + shaders::lighting_glsl + shaders::sphere_shading_glsl);
    prog_shadow_clear_ = compute_program(shaders::shadow_clear_comp, "shadow clear", "#version 450 core\n");
    prog_shadow_splat_ = compute_program(shaders::shadow_splat_comp, "shadow splat", "#version 450 core\n");
  } else {
    const std::string vert = std::string("#version 450 core\n") + shaders::sphere_bounds_glsl + shaders::sphere_vert;
    prog_sphere_ = program(vert.c_str(), shaders::sphere_frag, "sphere", true, shaders::sphere_shading_glsl);
    prog_water_ = program(shaders::mesh_vert, shaders::water_frag, "water", true);
  }
  prog_bond_ = program(shaders::bond_vert, shaders::bond_frag, "bond");
  prog_bond_cull_ = compute_program(shaders::bond_cull_comp, "bond cull");
  prog_mesh_ = program(shaders::mesh_vert, shaders::mesh_frag, "mesh", true, "", compute_spheres_ ? kShadowBuffer : "");
  prog_overlay_ = program(shaders::overlay_vert, shaders::overlay_frag, "overlay");
  prog_shadow_sphere_ = program(shaders::shadow_sphere_vert, shaders::shadow_sphere_frag, "shadow sphere");
  prog_shadow_mesh_ = program(shaders::mesh_vert, shaders::shadow_mesh_frag, "shadow mesh");

  // The sun's shadow map: a depth texture compared on lookup, over a box that holds the
  // legs and the sheet with room to drift its own size any way.
  shadow_size_ = s.height > 1440 ? 4096 : 2048;
  shadow_tex_ = GlObject::make(GlKind::kTexture);
  glBindTexture(GL_TEXTURE_2D, shadow_tex_);
  glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, shadow_size_, shadow_size_);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  shadow_fbo_ = GlObject::make(GlKind::kFramebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_tex_, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("OpenGL: shadow map framebuffer incomplete");
  // With the spheres by compute, so is their shadow (shaders/shadow_splat.comp): the legs'
  // depth is read from the texture without comparison into a buffer of the map's texels, where
  // the spheres are kept and the lit shaders compare (lighting.glsl, SHADOW_BUFFER).
  if (compute_spheres_) {
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_NONE);
    const std::size_t bytes = static_cast<std::size_t>(shadow_size_) * shadow_size_ * 4;
    GLint64 most = 0;
    glGetInteger64v(GL_MAX_SHADER_STORAGE_BLOCK_SIZE, &most);
    if (static_cast<std::size_t>(most) < bytes)
      throw std::runtime_error("OpenGL: this context's storage buffers hold " + std::to_string(most) +
                               " bytes; the shadow map by compute needs " + std::to_string(bytes) + " (" +
                               std::to_string(shadow_size_) + " texels square): render.spheres = \"raster\"");
    shadow_buf_ = GlObject::make(GlKind::kBuffer);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, shadow_buf_);
    glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(bytes), nullptr, GL_DYNAMIC_COPY);
    glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  }
  {
    const float ex = scene.hi.x - scene.lo.x, ey = scene.hi.y - scene.lo.y;
    float lo[3] = {scene.lo.x - ex, scene.lo.y - ey, std::min(scene.lo.z, scene.water_level) - 1.f};
    float hi[3] = {scene.hi.x + ex, scene.hi.y + ey, scene.hi.z + 1.f};
    for (const Vec3f& v : legs.vertices) {
      const float p[3] = {v.x, v.y, v.z};
      for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
    }
    const V3 sun = nrm(V3{kSunDirection.x, kSunDirection.y, kSunDirection.z});
    const V3 mid{0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2])};
    look_at(light_view_, V3{mid.x + sun.x, mid.y + sun.y, mid.z + sun.z}, mid, V3{0, 1, 0});
    float a[3] = {1e30f, 1e30f, 1e30f}, b[3] = {-1e30f, -1e30f, -1e30f};
    for (int k = 0; k < 8; ++k) {
      const float w[3] = {k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]};
      for (int r = 0; r < 3; ++r) {
        const float q =
            light_view_[r] * w[0] + light_view_[4 + r] * w[1] + light_view_[8 + r] * w[2] + light_view_[12 + r];
        a[r] = std::min(a[r], q), b[r] = std::max(b[r], q);
      }
    }
    ortho(light_proj_, a[0], b[0], a[1], b[1], -b[2] - 1.f, -a[2] + 1.f);
  }

  // Particles: one buffer of float4, one of float keys; spheres are instanced quads.
  vbo_pos_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_pos_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n_ * 16), nullptr, GL_DYNAMIC_DRAW);
  vbo_key_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_key_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n_ * 4), nullptr, GL_DYNAMIC_DRAW);
  vao_sphere_ = GlObject::make(GlKind::kVertexArray);
  glBindVertexArray(vao_sphere_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_pos_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 16, nullptr);
  glVertexAttribDivisor(0, 1);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_key_);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, 4, nullptr);
  glVertexAttribDivisor(1, 1);

  // Bonds: a compute pass lists the bonds that the spheres do not hide (shaders/bond_cull.comp),
  // and lines 2k, 2k + 1 are drawn for the k-th of them without attributes, the vertex shader
  // reading its index pair and its particles' positions from buffer textures (shaders/bond.vert).
  {
    GLint texels = 0;
    glGetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &texels);
    if (static_cast<std::size_t>(texels) < std::max(n_, nbonds_))
      throw std::runtime_error("OpenGL: this context's buffer textures hold " + std::to_string(texels) +
                               " texels; the bonds' lines read " + std::to_string(std::max(n_, nbonds_)));
  }
  vao_bond_ = GlObject::make(GlKind::kVertexArray);
  // The bonds a frame draws (shaders/bond_cull.comp): their indices and the indirect draw's
  // command, whose vertex count the compute pass sets.
  bond_drawn_buf_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, bond_drawn_buf_);
  glBufferData(GL_SHADER_STORAGE_BUFFER, static_cast<GLsizeiptr>(std::max<std::size_t>(nbonds_, 1) * 4), nullptr,
               GL_DYNAMIC_DRAW);
  bond_drawn_tex_ = GlObject::make(GlKind::kTexture);
  glBindTexture(GL_TEXTURE_BUFFER, bond_drawn_tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_R32UI, bond_drawn_buf_);
  bond_draw_cmd_buf_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, bond_draw_cmd_buf_);
  const GLuint no_lines[4] = {0, 1, 0, 0};  // vertex count, instances, first vertex, base instance
  glBufferData(GL_DRAW_INDIRECT_BUFFER, sizeof no_lines, no_lines, GL_DYNAMIC_DRAW);
  glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, 0);
  bond_pairs_buf_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_TEXTURE_BUFFER, bond_pairs_buf_);
  const std::vector<std::uint32_t> no_pair(2, 0);  // a texture buffer of no texels is not allowed
  const std::vector<std::uint32_t>& pairs = bond_pairs.empty() ? no_pair : bond_pairs;
  glBufferData(GL_TEXTURE_BUFFER, static_cast<GLsizeiptr>(pairs.size() * 4), pairs.data(), GL_STATIC_DRAW);
  bond_pairs_tex_ = GlObject::make(GlKind::kTexture);
  glBindTexture(GL_TEXTURE_BUFFER, bond_pairs_tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RG32UI, bond_pairs_buf_);
  pos_tex_ = GlObject::make(GlKind::kTexture);
  glBindTexture(GL_TEXTURE_BUFFER, pos_tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, vbo_pos_);
  tbo_buf_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_TEXTURE_BUFFER, tbo_buf_);
  const std::vector<float> zeros(std::max<std::size_t>(nbonds_, 1), 0.f);  // intact, undamaged
  glBufferData(GL_TEXTURE_BUFFER, static_cast<GLsizeiptr>(zeros.size() * 4), zeros.data(), GL_DYNAMIC_DRAW);
  tbo_tex_ = GlObject::make(GlKind::kTexture);
  glBindTexture(GL_TEXTURE_BUFFER, tbo_tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_R32F, tbo_buf_);

  // Legs.
  vao_mesh_ = GlObject::make(GlKind::kVertexArray);
  glBindVertexArray(vao_mesh_);
  vbo_mesh_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_mesh_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(legs.vertices.size() * 12), legs.vertices.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  ebo_mesh_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_mesh_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(legs.triangles.size() * 4), legs.triangles.data(),
               GL_STATIC_DRAW);

  // Water and seabed quads (two triangles each) well beyond the sheet.
  const float m = 0.6f * std::max(scene.hi.x - scene.lo.x, scene.hi.y - scene.lo.y) + 30.f;
  const float cx = 0.5f * (scene.lo.x + scene.hi.x), cy = 0.5f * (scene.lo.y + scene.hi.y);
  water_rect_[0] = cx - m * 1.5f, water_rect_[1] = cy - m * 1.5f;  // the water quad's, for the spheres' shading
  water_rect_[2] = cx + m * 1.5f, water_rect_[3] = cy + m * 1.5f;
  std::vector<float> q;
  for (float z : {scene.water_level, scene.seabed})
    for (auto [x, y] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, -1}, {1, 1}, {-1, 1}}) {
      q.push_back(cx + x * m * 1.5f);
      q.push_back(cy + y * m * 1.5f);
      q.push_back(z);
    }
  vao_quad_ = GlObject::make(GlKind::kVertexArray);
  glBindVertexArray(vao_quad_);
  vbo_quad_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_quad_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(q.size() * 4), q.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);

  vao_overlay_ = GlObject::make(GlKind::kVertexArray);
  glBindVertexArray(vao_overlay_);
  vbo_overlay_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_overlay_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 24, nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 24, reinterpret_cast<void*>(8));

  pbo_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo_);
  glBufferData(GL_PIXEL_PACK_BUFFER, static_cast<GLsizeiptr>(s.width) * s.height * 4, nullptr, GL_STREAM_READ);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glBindVertexArray(0);
  check_gl("renderer set-up");
}

void Renderer::upload(const float* pos, const float* keys, const float* bonds) {
  glBindBuffer(GL_ARRAY_BUFFER, vbo_pos_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n_ * 16), pos);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_key_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n_ * 4), keys);
  if (nbonds_) {
    glBindBuffer(GL_TEXTURE_BUFFER, tbo_buf_);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, static_cast<GLsizeiptr>(nbonds_ * 4), bonds);
  }
}

void Renderer::add_chart_sample(double t, const std::vector<double>& fx) {
  chart_t_.push_back(t);
  for (std::size_t k = 0; k < chart_fx_.size() && k < fx.size(); ++k) chart_fx_[k].push_back(fx[k]);
}

void Renderer::camera(const View& v, float view[16], float proj[16], Vec3f follow) const {
  const V3 lo{scene_.lo.x, scene_.lo.y, scene_.lo.z}, hi{scene_.hi.x, scene_.hi.y, scene_.hi.z};
  const float ext = std::max({hi.x - lo.x, hi.y - lo.y, 4.f});
  V3 c{0.5f * (lo.x + hi.x), 0.5f * (lo.y + hi.y), scene_.water_level};
  // Frame the ice and the legs: the centre lies between the sheet and the first leg.
  c.x = 0.5f * (c.x + scene_.focus.x);
  const float span = std::max(ext, std::abs(scene_.focus.x - lo.x) + 2.f);
  V3 eye, up{0, 0, 1};
  switch (v.camera) {
    case CameraPreset::kRearLegs:
      c = {scene_.rear_focus.x, scene_.rear_focus.y, scene_.water_level};
      eye = {c.x - 0.55f * scene_.rear_span, c.y - 0.75f * scene_.rear_span, c.z + 0.45f * scene_.rear_span};
      break;
    case CameraPreset::kTop:
      eye = {c.x, c.y, c.z + 1.05f * span};
      up = {1, 0, 0};
      break;
    case CameraPreset::kOblique:
      eye = {c.x - 0.45f * span, c.y - 0.65f * span, c.z + 0.55f * span};
      break;
    case CameraPreset::kSide:
      eye = {c.x, c.y - 1.1f * span, c.z + 0.12f * span};
      break;
    case CameraPreset::kLeg:
      c = {scene_.focus.x, scene_.focus.y, scene_.water_level};
      eye = {c.x - 9.f, c.y - 12.f, c.z + 7.f};
      break;
    case CameraPreset::kFollow:
      c = {follow.x, follow.y, scene_.water_level};
      eye = {c.x - 0.35f * ext, c.y - 0.55f * ext, c.z + 0.45f * ext};
      break;
    case CameraPreset::kPath: {
      const auto& k = s_.path;
      if (k.empty()) throw std::invalid_argument("camera path without keyframes");
      std::size_t i = 0;
      while (i + 1 < k.size() && k[i + 1].time <= time_) ++i;
      const CameraKey& a = k[i];
      const CameraKey& b = k[std::min(i + 1, k.size() - 1)];
      const float u = b.time > a.time ? float(std::clamp((time_ - a.time) / (b.time - a.time), 0.0, 1.0)) : 0.f;
      auto lerp = [u](Vec3f p, Vec3f q) {
        return V3{p.x + u * (q.x - p.x), p.y + u * (q.y - p.y), p.z + u * (q.z - p.z)};
      };
      eye = lerp(a.eye, b.eye);
      c = lerp(a.target, b.target);
      break;
    }
  }
  if (v.camera == CameraPreset::kTop) up = {0, 1, 0};
  look_at(view, eye, c, up);
  perspective(proj, 45.f * 3.14159265f / 180.f, float(v.w) / v.h, 0.5f, 10.f * span + 100.f);
}

Renderer::ViewMatrices Renderer::view_matrices(const View& v, Vec3f follow) const {
  ViewMatrices m;
  camera(v, m.view, m.proj, follow);
  inverse_rigid(m.view, m.view_inv);
  multiply(light_view_, m.view_inv, m.light_from_view);
  multiply(light_proj_, m.light_from_view, m.light_from_view);
  // Light from above-left (the sun of the shadow map), in view space.
  const V3 lw = nrm(V3{kSunDirection.x, kSunDirection.y, kSunDirection.z});
  const float* w = m.view;
  const V3 lv = nrm(V3{w[0] * lw.x + w[4] * lw.y + w[8] * lw.z, w[1] * lw.x + w[5] * lw.y + w[9] * lw.z,
                       w[2] * lw.x + w[6] * lw.y + w[10] * lw.z});
  m.light_dir[0] = lv.x, m.light_dir[1] = lv.y, m.light_dir[2] = lv.z;
  return m;
}

void Renderer::view_uniforms(unsigned p, const ViewMatrices& m) const {
  static constexpr float kWaterRgb[3] = {0.05f, 0.22f, 0.33f};
  glUseProgram(p);
  glUniformMatrix4fv(glGetUniformLocation(p, "view"), 1, GL_FALSE, m.view);
  glUniformMatrix4fv(glGetUniformLocation(p, "proj"), 1, GL_FALSE, m.proj);
  if (const GLint l = glGetUniformLocation(p, "light_dir"); l >= 0) glUniform3fv(l, 1, m.light_dir);
  // lighting.glsl's, those a program uses (the others are compiled out: location -1, ignored).
  glUniform1i(glGetUniformLocation(p, "shadow_map"), 1);
  glUniform1i(glGetUniformLocation(p, "shadow_size"), shadow_size_);
  glUniform1i(glGetUniformLocation(p, "shadows"), s_.depth_cues);
  glUniformMatrix4fv(glGetUniformLocation(p, "view_inv"), 1, GL_FALSE, m.view_inv);
  glUniformMatrix4fv(glGetUniformLocation(p, "light_from_view"), 1, GL_FALSE, m.light_from_view);
  glUniform1f(glGetUniformLocation(p, "water_level"), scene_.water_level);
  glUniform3fv(glGetUniformLocation(p, "water_color"), 1, kWaterRgb);
}

// What the graphics pipeline draws of one view, into its viewport of the scene's framebuffer.
void Renderer::draw_view(const View& v, float frame, Vec3f follow) {
  glViewport(v.x, v.y, v.w, v.h);
  const ViewMatrices m = view_matrices(v, follow);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, shadow_tex_);
  glActiveTexture(GL_TEXTURE0);
  // Seabed, legs.
  view_uniforms(prog_mesh_, m);
  glBindVertexArray(vao_quad_);
  glUniform4f(glGetUniformLocation(prog_mesh_, "color"), 0.45f, 0.40f, 0.30f, 1.f);
  glDrawArrays(GL_TRIANGLES, 6, 6);
  glBindVertexArray(vao_mesh_);
  glUniform4f(glGetUniformLocation(prog_mesh_, "color"), 0.95f, 0.72f, 0.15f, 1.f);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(ntri_ * 3), GL_UNSIGNED_INT, nullptr);
  if (!compute_spheres_) {  // the impostors (shaders/sphere.vert, sphere.frag)
    view_uniforms(prog_sphere_, m);
    glUniform1i(glGetUniformLocation(prog_sphere_, "color_mode"), static_cast<int>(s_.color));
    glUniform2f(glGetUniformLocation(prog_sphere_, "key_range"), s_.key_range[0], s_.key_range[1]);
    glBindVertexArray(vao_sphere_);
    span_mark(kSpheres, true);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(n_));
    span_mark(kSpheres, false);
    glDepthFunc(GL_LEQUAL);  // a bond's line over its sphere where they meet
  }
  // Bonds: only those the cull listed (in practice the bonds whose particles have parted), by
  // an indirect draw whose vertex count it set; with compute spheres the spheres' passes take
  // the nearer of a line and a sphere at each sample.
  if (nbonds_) {
    view_uniforms(prog_bond_, m);
    bond_inputs(prog_bond_, frame);
    glActiveTexture(GL_TEXTURE4);
    glBindTexture(GL_TEXTURE_BUFFER, bond_drawn_tex_);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(glGetUniformLocation(prog_bond_, "drawn"), 4);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, bond_draw_cmd_buf_);
    glBindVertexArray(vao_bond_);
    glLineWidth(1.5f);
    span_mark(kBonds, true);
    glDrawArraysIndirect(GL_LINES, nullptr);  // the lines of the bonds bond_cull.comp listed
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    span_mark(kBonds, false);
  }
  glDepthFunc(GL_LESS);
  if (!compute_spheres_) {  // the water: translucent, after the opaque scene
    glEnable(GL_BLEND);
    glDepthMask(GL_FALSE);
    glBindVertexArray(vao_quad_);
    if (s_.depth_cues) {  // the sky's reflection over what the lit shaders tinted (premultiplied)
      glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
      view_uniforms(prog_water_, m);
    } else {  // a flat tint
      glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
      view_uniforms(prog_mesh_, m);
      glUniform4f(glGetUniformLocation(prog_mesh_, "color"), 0.10f, 0.30f, 0.55f, 0.55f);
    }
    glDrawArrays(GL_TRIANGLES, 0, 6);
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
  }
}

namespace {

void set_view_box(GLuint p, const int vp[4], int frame_width, int samples, const float* sample_pos) {
  glUniform4i(glGetUniformLocation(p, "viewport"), vp[0], vp[1], vp[2], vp[3]);
  glUniform1i(glGetUniformLocation(p, "frame_width"), frame_width);
  glUniform2fv(glGetUniformLocation(p, "sample_pos"), samples, sample_pos);
}

}  // namespace

void Renderer::splat_view(const View& v, Vec3f follow) {
  if (n_ == 0) return;
  const ViewMatrices m = view_matrices(v, follow);
  const int vp[4] = {v.x, v.y, v.w, v.h};
  view_uniforms(prog_sphere_splat_, m);
  set_view_box(prog_sphere_splat_, vp, s_.width, samples_, sample_pos_);
  glUniform1ui(glGetUniformLocation(prog_sphere_splat_, "count"), static_cast<GLuint>(n_));
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, vbo_pos_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, splat_depth_buf_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, splat_nearest_buf_);
  const GLuint groups = static_cast<GLuint>((n_ + 63) / 64);
  for (int pass = 0; pass < 2; ++pass) {  // the nearest depth, then the sphere there
    glUniform1i(glGetUniformLocation(prog_sphere_splat_, "pass"), pass);
    glDispatchCompute(groups, 1, 1);
    glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  }
}

void Renderer::shade_view(const View& v, Vec3f follow) {
  const ViewMatrices m = view_matrices(v, follow);
  const int vp[4] = {v.x, v.y, v.w, v.h};
  const GLuint p = prog_sphere_shade_;
  view_uniforms(p, m);
  set_view_box(p, vp, s_.width, samples_, sample_pos_);
  glUniform1i(glGetUniformLocation(p, "color_mode"), static_cast<int>(s_.color));
  glUniform2f(glGetUniformLocation(p, "key_range"), s_.key_range[0], s_.key_range[1]);
  glUniform4fv(glGetUniformLocation(p, "water_rect"), 1, water_rect_);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, shadow_tex_);
  glActiveTexture(GL_TEXTURE5);
  glBindTexture(samples_ > 1 ? GL_TEXTURE_2D_MULTISAMPLE : GL_TEXTURE_2D, scene_color_tex_);
  glActiveTexture(GL_TEXTURE0);
  glUniform1i(glGetUniformLocation(p, "scene_color"), 5);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, vbo_pos_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, splat_depth_buf_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, splat_nearest_buf_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 3, vbo_key_);
  glBindImageTexture(0, color_tex_, 0, GL_FALSE, 0, GL_WRITE_ONLY, GL_RGBA8);
  glDispatchCompute(static_cast<GLuint>((v.w + 7) / 8), static_cast<GLuint>((v.h + 7) / 8), 1);
}

void Renderer::bond_inputs(unsigned prog, float frame) {
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_BUFFER, tbo_tex_);
  glActiveTexture(GL_TEXTURE2);
  glBindTexture(GL_TEXTURE_BUFFER, bond_pairs_tex_);
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_BUFFER, pos_tex_);
  glActiveTexture(GL_TEXTURE0);
  glUniform1i(glGetUniformLocation(prog, "bond_state"), 0);
  glUniform1i(glGetUniformLocation(prog, "bond_pairs"), 2);
  glUniform1i(glGetUniformLocation(prog, "positions"), 3);
  glUniform1f(glGetUniformLocation(prog, "frame"), frame);
  glUniform1f(glGetUniformLocation(prog, "fade_frames"), s_.fade_frames);
}

void Renderer::set_timing(bool on) {
  if (on && marks_.empty()) {
    GLint bits = 0;
    glGetQueryiv(GL_TIMESTAMP, GL_QUERY_COUNTER_BITS, &bits);
    if (bits <= 0) throw std::runtime_error("OpenGL: this context has no timer queries (GL_TIMESTAMP has 0 bits)");
    for (int k = 0; k < kMarks; ++k) marks_.push_back(GlObject::make(GlKind::kQuery));
    for (auto& span : span_marks_)
      for (std::size_t k = 0; k < 2 * (views().size() + 1); ++k)
        span.push_back(GlObject::make(GlKind::kQuery));  // and the bonds' cull
  }
  timing_on_ = on;
  check_gl("set_timing");
}

void Renderer::mark(Mark m) {
  if (frame_timed_) glQueryCounter(marks_[m], GL_TIMESTAMP);
}

void Renderer::span_mark(Span s, bool begin) {
  if (!frame_timed_) return;
  int& next = span_mark_next_[s];
  const bool open = next % 2 == 1;  // a begin without its end yet
  if (begin == open || next >= static_cast<int>(span_marks_[s].size())) return;
  glQueryCounter(span_marks_[s][next++], GL_TIMESTAMP);
}

// The spheres by compute: each sample's depth starts at the pipeline's, then each view's
// spheres are ray-cast into it and each view's pixels shaded and resolved into fbo_'s colour.
void Renderer::draw_spheres(Vec3f follow) {
  span_mark(kSpheres, true);
  glUseProgram(prog_sphere_clear_);
  glActiveTexture(GL_TEXTURE5);
  glBindTexture(samples_ > 1 ? GL_TEXTURE_2D_MULTISAMPLE : GL_TEXTURE_2D, scene_depth_tex_);
  glActiveTexture(GL_TEXTURE0);
  glUniform1i(glGetUniformLocation(prog_sphere_clear_, "scene_depth"), 5);
  glUniform2i(glGetUniformLocation(prog_sphere_clear_, "frame_size"), s_.width, s_.height);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, splat_depth_buf_);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 2, splat_nearest_buf_);
  glDispatchCompute(static_cast<GLuint>((s_.width + 7) / 8), static_cast<GLuint>((s_.height + 7) / 8), 1);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  for (const View& v : views()) splat_view(v, follow);
  span_mark(kSpheres, false);
  for (const View& v : views()) shade_view(v, follow);
  // The frame's colour as an image, then drawn on (overlay) and read (glReadPixels).
  glMemoryBarrier(GL_FRAMEBUFFER_BARRIER_BIT | GL_TEXTURE_UPDATE_BARRIER_BIT | GL_PIXEL_BUFFER_BARRIER_BIT |
                  GL_SHADER_STORAGE_BARRIER_BIT);  // and the next frame's clear after these reads
}

// The spheres' shadow by compute: the map's texels start at the legs' depth, then each sphere
// keeps its cap's depth where it is nearer the sun (shaders/shadow_clear.comp, shadow_splat.comp).
void Renderer::shadow_spheres() {
  glUseProgram(prog_shadow_clear_);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, shadow_tex_);
  glActiveTexture(GL_TEXTURE0);
  glUniform1i(glGetUniformLocation(prog_shadow_clear_, "mesh_depth"), 1);
  glUniform1i(glGetUniformLocation(prog_shadow_clear_, "shadow_size"), shadow_size_);
  const GLuint tiles = static_cast<GLuint>((shadow_size_ + 7) / 8);
  glDispatchCompute(tiles, tiles, 1);
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
  if (n_ > 0) {
    glUseProgram(prog_shadow_splat_);
    glUniformMatrix4fv(glGetUniformLocation(prog_shadow_splat_, "light_view"), 1, GL_FALSE, light_view_);
    glUniformMatrix4fv(glGetUniformLocation(prog_shadow_splat_, "light_proj"), 1, GL_FALSE, light_proj_);
    glUniform1i(glGetUniformLocation(prog_shadow_splat_, "shadow_size"), shadow_size_);
    glUniform1ui(glGetUniformLocation(prog_shadow_splat_, "count"), static_cast<GLuint>(n_));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, vbo_pos_);
    glDispatchCompute(static_cast<GLuint>((n_ + 63) / 64), 1, 1);
  }
  // The lit shaders of the views read it (the graphics pipeline's and the shading pass's).
  glMemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT);
}

void Renderer::draw(double time, float frame, Vec3f follow) {
  time_ = time;
  for (int& next : span_mark_next_) next = 0;
  frame_timed_ = timing_on_;  // read() reads the marks of a frame that wrote them
  mark(kStart);
  glBindFramebuffer(GL_FRAMEBUFFER, scene_fbo_);
  glViewport(0, 0, s_.width, s_.height);
  glClearColor(0.55f, 0.68f, 0.80f, 1.f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  // lighting.glsl reads the shadow map's buffer with the spheres by compute (never unbound,
  // though without depth cues it is not read).
  if (compute_spheres_) glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 4, shadow_buf_);
  if (s_.depth_cues) {  // the sun's depth: legs and spheres
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo_);
    glViewport(0, 0, shadow_size_, shadow_size_);
    glClear(GL_DEPTH_BUFFER_BIT);
    for (GLuint prog : {GLuint(prog_shadow_mesh_), GLuint(prog_shadow_sphere_)}) {
      glUseProgram(prog);
      glUniformMatrix4fv(glGetUniformLocation(prog, prog == prog_shadow_mesh_ ? "view" : "light_view"), 1, GL_FALSE,
                         light_view_);
      glUniformMatrix4fv(glGetUniformLocation(prog, prog == prog_shadow_mesh_ ? "proj" : "light_proj"), 1, GL_FALSE,
                         light_proj_);
    }
    glUseProgram(prog_shadow_mesh_);
    glBindVertexArray(vao_mesh_);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(ntri_ * 3), GL_UNSIGNED_INT, nullptr);
    if (compute_spheres_) {
      shadow_spheres();
    } else {
      glUseProgram(prog_shadow_sphere_);
      glBindVertexArray(vao_sphere_);
      glDrawArraysInstanced(GL_TRIANGLES, 0, 3, static_cast<GLsizei>(n_));  // one triangle a disc
    }
    glBindFramebuffer(GL_FRAMEBUFFER, scene_fbo_);
    glViewport(0, 0, s_.width, s_.height);
  }
  mark(kShadowDone);
  if (nbonds_) {  // the bonds that show, once for all views (timed with the bonds' lines)
    span_mark(kBonds, true);
    const GLuint no_lines[4] = {0, 1, 0, 0};
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, bond_draw_cmd_buf_);
    glBufferSubData(GL_DRAW_INDIRECT_BUFFER, 0, sizeof no_lines, no_lines);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    glUseProgram(prog_bond_cull_);
    bond_inputs(prog_bond_cull_, frame);
    glUniform1ui(glGetUniformLocation(prog_bond_cull_, "nbonds"), static_cast<GLuint>(nbonds_));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, bond_draw_cmd_buf_);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, bond_drawn_buf_);
    glDispatchCompute(static_cast<GLuint>((nbonds_ + 255) / 256), 1, 1);
    glMemoryBarrier(GL_COMMAND_BARRIER_BIT | GL_TEXTURE_FETCH_BARRIER_BIT);  // the draw's count, the lines' list
    span_mark(kBonds, false);
  }
  for (const View& v : views()) draw_view(v, frame, follow);
  mark(kViewsDone);
  if (compute_spheres_) {
    draw_spheres(follow);
  } else {  // resolve: one colour a pixel, the mean of its samples
    glBindFramebuffer(GL_READ_FRAMEBUFFER, scene_fbo_);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_);
    glBlitFramebuffer(0, 0, s_.width, s_.height, 0, 0, s_.width, s_.height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, s_.width, s_.height);
  mark(kResolved);
  if (s_.overlay) draw_overlay(time, follow);
  mark(kOverlaid);
  glBindVertexArray(0);
  check_gl("draw");
}

namespace {

// Leg colours of the chart and its legend (Okabe & Ito's colour-blind-safe palette).
constexpr std::array<std::array<float, 4>, 8> kLegColors{{{0.90f, 0.62f, 0.00f, 1},
                                                          {0.34f, 0.71f, 0.91f, 1},
                                                          {0.00f, 0.62f, 0.45f, 1},
                                                          {0.94f, 0.89f, 0.26f, 1},
                                                          {0.00f, 0.45f, 0.70f, 1},
                                                          {0.84f, 0.37f, 0.00f, 1},
                                                          {0.80f, 0.47f, 0.65f, 1},
                                                          {0.60f, 0.60f, 0.60f, 1}}};

// A round tick step (1, 2 or 5 x 10^k) giving about `n` ticks over `span`.
double tick_step(double span, int n) {
  const double raw = std::max(span, 1e-12) / n, p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * p >= raw) return m * p;
  return 10.0 * p;
}

}  // namespace

std::vector<Renderer::ViewRays> Renderer::view_rays(Vec3f follow) const {
  std::vector<ViewRays> out;
  for (const View& v : views()) {
    ViewRays r;
    r.v = v;
    r.top = float(s_.height - v.y - v.h);
    float view[16], proj[16];
    camera(v, view, proj, follow);
    inverse_rigid(view, r.inv);
    r.px = proj[0], r.py = proj[5];
    out.push_back(r);
  }
  return out;
}

bool Renderer::sees_ice(const std::vector<ViewRays>& views, float x, float y) const {
  for (const ViewRays& r : views) {
    const View& v = r.v;
    if (!(x >= v.x && x < v.x + v.w && y >= r.top && y < r.top + v.h)) continue;
    // The pixel's ray in view space (the symmetric perspective: x_ndc = proj[0] x / -z), then
    // in the scene's: from the eye along d, at a distance t of view depth.
    const float nx = 2.f * (x - float(v.x)) / float(v.w) - 1.f, ny = 1.f - 2.f * (y - r.top) / float(v.h);
    const float dv[3] = {nx / r.px, ny / r.py, -1.f};
    const float eye[3] = {r.inv[12], r.inv[13], r.inv[14]};
    float d[3];
    for (int k = 0; k < 3; ++k) d[k] = r.inv[k] * dv[0] + r.inv[4 + k] * dv[1] + r.inv[8 + k] * dv[2];
    // Slabs of the box: the ray meets it where the three intervals overlap, in front of the eye.
    const Vec3f &a0 = scene_.lo, &b0 = scene_.hi, &ra = scene_.reach_lo, &rb = scene_.reach_hi;
    const float lo[3] = {a0.x + ra.x, a0.y + ra.y, a0.z + ra.z}, hi[3] = {b0.x + rb.x, b0.y + rb.y, b0.z + rb.z};
    float t0 = 0.f, t1 = std::numeric_limits<float>::max();
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0.f) {
        if (eye[k] < lo[k] || eye[k] > hi[k]) return false;
        continue;
      }
      float ta = (lo[k] - eye[k]) / d[k], tb = (hi[k] - eye[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    return t0 <= t1;
  }
  return false;
}

bool Renderer::shows_sheet(float x, float y, Vec3f follow) const { return sees_ice(view_rays(follow), x, y); }

OverlayLayout Renderer::layout_overlay(Vec3f follow) const {
  OverlayLayout L;
  const float sc = std::max(1.5f, s_.height / 360.f), W = float(s_.width), H = float(s_.height);
  L.scale = sc;
  L.time_box = {8, 8, 8 + 95 * sc, 8 + 12 * sc};
  L.color_legend = {8, H - 30 * sc - 4, 8 + 180 * sc, H - 8 * sc};
  if (chart_t_.empty() || chart_fx_.empty()) return L;
  // The chart (axes inside) and, beside it, the legend of the legs with their load bars.
  const float cw = std::min(0.34f * W, 150 * sc * W / H), ch = std::min(0.24f * H, 75 * sc);
  const float lw = 86 * sc, lh = std::max(ch, (8 + 11 * float(std::min<std::size_t>(scene_.legs.size(), 8))) * sc);
  const float pw = cw + 6 + lw, ph = std::max(ch, lh);
  // The corners it may take, each clear of the time and the colour legend; the one that
  // hides the least of the ice (sees_ice: the sheet's box over the run's drift) wins, top right on a tie.
  const std::vector<ViewRays> rays = view_rays(follow);  // once a frame, for the 288 points of each corner
  auto over_ice = [&](float x, float y) { return sees_ice(rays, x, y); };
  const float m = 10;
  std::vector<std::array<float, 2>> corners{
      {W - pw - m, m}, {W - pw - m, H - ph - m}, {m, L.time_box[3] + 6}, {m, L.color_legend[1] - ph - 6}};
  if (s_.layout == Layout::kQuad) corners.push_back({m, 0.5f * H + 12 * sc});  // the side view's sky
  int best = 0;
  float best_hidden = 2.f;
  for (int c = 0; c < static_cast<int>(corners.size()); ++c) {
    const auto [x0, y0] = corners[c];
    if (y0 < 0 || y0 + ph > H || x0 < 0) continue;
    int hidden = 0;
    for (int i = 0; i < 24; ++i)
      for (int j = 0; j < 12; ++j) hidden += over_ice(x0 + pw * (i + 0.5f) / 24, y0 + ph * (j + 0.5f) / 12);
    const float f = hidden / 288.f;
    if (f < best_hidden - 1e-6f) best = c, best_hidden = f;
  }
  L.hidden_ice = best_hidden;
  const auto [x0, y0] = corners[best];
  L.chart = {x0, y0, x0 + cw, y0 + ch};
  L.legend = {x0 + cw + 6, y0, x0 + pw, y0 + lh};
  // The plot area inside the chart: room for the load labels left, the time labels below.
  L.plot = {L.chart[0] + 34 * sc * 0.7f, L.chart[1] + 12 * sc * 0.7f, L.chart[2] - 6, L.chart[3] - 12 * sc * 0.7f};
  return L;
}

void Renderer::draw_overlay(double time, Vec3f follow) {
  std::vector<float> v;  // x, y, r, g, b, a per vertex (triangles)
  auto quad = [&](float x0, float y0, float x1, float y1, std::array<float, 4> c) {
    for (auto [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y0}, {x1, y1}, {x0, y1}})
      v.insert(v.end(), {x, y, c[0], c[1], c[2], c[3]});
  };
  auto text = [&](float x, float y, const std::string& s, float scale, std::array<float, 4> c) {
    static char buf[60000];
    const int nq = stb_easy_font_print(0, 0, const_cast<char*>(s.c_str()), nullptr, buf, sizeof buf);
    const float* q = reinterpret_cast<const float*>(buf);  // 4 vertices of (x, y, z, rgba8) = 16 bytes each
    for (int k = 0; k < nq; ++k) {
      const float* p = q + k * 16;
      quad(std::round(x + scale * p[0]), std::round(y + scale * p[1]), std::round(x + scale * p[8]),
           std::round(y + scale * p[9]), c);
    }
    return float(stb_easy_font_width(const_cast<char*>(s.c_str()))) * scale;
  };
  const std::array<float, 4> white{1, 1, 1, 1}, panel{0, 0, 0, 0.55f}, grid{1, 1, 1, 0.18f};
  layout_ = layout_overlay(follow);
  const OverlayLayout& L = layout_;
  const float sc = L.scale;
  if (s_.layout == Layout::kQuad) {  // the views' borders and names (top centre of each)
    const float W = float(s_.width), H = float(s_.height);
    quad(0.5f * W - 1, 0, 0.5f * W + 1, H, {0, 0, 0, 0.8f});
    quad(0, 0.5f * H - 1, W, 0.5f * H + 1, {0, 0, 0, 0.8f});
    const char* names[] = {"top", "oblique", "side", "rear legs"};
    const std::vector<View> vs = views();
    for (std::size_t k = 0; k < vs.size() && k < 4; ++k) {
      const float w = float(stb_easy_font_width(const_cast<char*>(names[k]))) * sc * 0.8f;
      const float x = vs[k].x + 0.5f * (vs[k].w - w), y = float(s_.height - vs[k].y - vs[k].h) + 4;
      quad(x - 4, y - 2, x + w + 4, y + 9 * sc, {0, 0, 0, 0.45f});
      text(x, y, names[k], sc * 0.8f, white);
    }
  }
  char tbuf[64];
  std::snprintf(tbuf, sizeof tbuf, "t = %.2f s", time);
  quad(L.time_box[0], L.time_box[1], L.time_box[2], L.time_box[3], panel);
  text(12, 10, tbuf, sc, white);

  // Legend of the colour mode: a ramp, or for floes the colours being categories.
  const float lx = L.color_legend[0], ly = L.color_legend[1] + 4;
  quad(L.color_legend[0], L.color_legend[1], L.color_legend[2], L.color_legend[3], panel);
  if (s_.color == ColorMode::kFloe) {
    text(lx + 4, ly, "colour: one a floe (bonded piece)", sc * 0.8f, white);
    for (int k = 0; k < 8; ++k) {  // the shader's hash colours of a few floe labels
      const float hs = std::sin(float(k * 97 + 13) * 12.9898f) * 43758.5453f, h = hs - std::floor(hs);
      std::array<float, 4> c{0, 0, 0, 1};
      for (int i = 0; i < 3; ++i) {
        const float pp = std::abs(std::fmod(h + (3 - i) / 3.f, 1.f) * 6.f - 3.f);
        c[i] = (1.f + 0.55f * (std::clamp(pp - 1.f, 0.f, 1.f) - 1.f)) * 0.95f;
      }
      quad(lx + 4 + k * 20 * sc, ly + 10 * sc, lx + 4 + k * 20 * sc + 16 * sc, ly + 18 * sc, c);
    }
  } else {
    const char* names[] = {"bond state: intact -> broken", "", "speed", "depth"};
    char range[96];
    if (s_.color == ColorMode::kBondState)
      std::snprintf(range, sizeof range, "%s", names[0]);
    else
      std::snprintf(range, sizeof range, "%s: %g -> %g %s", names[static_cast<int>(s_.color)], s_.key_range[0],
                    s_.key_range[1], s_.color == ColorMode::kSpeed ? "m/s" : "m");
    text(lx + 4, ly, range, sc * 0.8f, white);
    for (int k = 0; k < 20; ++k) {
      const float t = k / 19.f;
      std::array<float, 4> c = t < 0.5f ? std::array<float, 4>{0.86f + (0.98f - 0.86f) * 2 * t, 0.92f - 0.12f * 2 * t,
                                                               0.97f - 0.72f * 2 * t, 1}
                                        : std::array<float, 4>{0.98f - 0.13f * (2 * t - 1), 0.80f - 0.68f * (2 * t - 1),
                                                               0.25f - 0.15f * (2 * t - 1), 1};
      quad(lx + 4 + k * 8 * sc, ly + 10 * sc, lx + 4 + (k + 1) * 8 * sc, ly + 18 * sc, c);
    }
  }
  // Status line (jamming) above the legend.
  if (!status_.empty()) {
    const float w = 6.0f * sc * static_cast<float>(status_.size()) * 0.8f + 10, y = L.color_legend[1] - 16 * sc;
    quad(lx, y, lx + w, y + 12 * sc,
         status_alert_ ? std::array<float, 4>{0.75f, 0.05f, 0.05f, 0.8f} : std::array<float, 4>{0, 0, 0, 0.45f});
    text(lx + 4, y + 2, status_, sc * 0.8f, white);
  }
  // Strip chart of each leg's Fx (the interval means) over the last 10 s: a time axis in s,
  // a load axis in kN from 0 to the running maximum; the legend with each leg's colour, name,
  // and a bar of its latest load beside it, never under the traces.
  if (!chart_t_.empty() && !chart_fx_.empty()) {
    const auto& C = L.chart;
    const auto& P = L.plot;
    quad(C[0], C[1], C[2], C[3], panel);
    double fmax = 1.0;
    for (const auto& f : chart_fx_)
      for (double x : f) fmax = std::max(fmax, x);
    const double t1 = std::max(chart_t_.back(), 10.0), t0 = t1 - 10.0;
    const float ts = sc * 0.7f;
    const double fstep = tick_step(fmax / 1e3, 3) * 1e3;
    const double ftop = std::ceil(fmax / fstep - 1e-9) * fstep;
    auto px = [&](double t) { return P[0] + (P[2] - P[0]) * float((t - t0) / (t1 - t0)); };
    auto py = [&](double f) { return P[3] - (P[3] - P[1]) * float(std::clamp(f / ftop, 0.0, 1.0)); };
    for (double f = 0; f <= ftop + 1e-6 * fstep; f += fstep) {
      quad(P[0], py(f), P[2], py(f) + 1, grid);
      char b[32];
      std::snprintf(b, sizeof b, "%.0f", f / 1e3);
      const float tw = float(stb_easy_font_width(b)) * ts;
      if (f > 0) text(P[0] - tw - 3, py(f) - 3.5f * ts, b, ts, white);  // 0: the time axis' corner
    }
    const double tstep = tick_step(t1 - t0, 5);
    for (double t = std::ceil(t0 / tstep) * tstep; t <= t1 + 1e-9; t += tstep) {
      quad(px(t), P[1], px(t) + 1, P[3], grid);
      char b[32];
      std::snprintf(b, sizeof b, "%g", t);
      text(px(t) - float(stb_easy_font_width(b)) * ts * 0.5f, P[3] + 2, b, ts, white);
    }
    text(C[0] + 3, C[1] + 2, "Fx, kN", ts, white);
    for (std::size_t l = 0; l < chart_fx_.size(); ++l)
      for (std::size_t k = 1; k < chart_t_.size(); ++k) {
        if (chart_t_[k] < t0) continue;
        const float xa = px(std::max(chart_t_[k - 1], t0)), xb = px(chart_t_[k]);
        const float ya = py(chart_fx_[l][k - 1]), yb = py(chart_fx_[l][k]);
        quad(std::min(xa, xb), std::min(ya, yb) - 1, std::max(xa, xb) + 1, std::max(ya, yb) + 1,
             kLegColors[l % kLegColors.size()]);
      }
    const auto& G = L.legend;
    quad(G[0], G[1], G[2], G[3], panel);
    text(G[0] + 4, G[1] + 2, "legs: Fx now", ts, white);
    for (std::size_t l = 0; l < scene_.legs.size() && l < kLegColors.size(); ++l) {
      const float y = G[1] + (8 + 11 * float(l)) * sc;
      const auto& col = kLegColors[l % kLegColors.size()];
      quad(G[0] + 4, y + 1, G[0] + 4 + 7 * sc, y + 7 * sc, col);
      const float nx = G[0] + 6 + 9 * sc;
      text(nx, y, scene_.legs[l].substr(0, 14), ts, white);
      // The bar of the latest load, on the legend's scale of the chart's axis.
      const double f = l < chart_fx_.size() && !chart_fx_[l].empty() ? chart_fx_[l].back() : 0.0;
      const float bx0 = nx, bx1 = G[2] - 4, by = y + 7.5f * ts;
      quad(bx0, by, bx1, by + 2 * ts, grid);
      quad(bx0, by, bx0 + (bx1 - bx0) * float(std::clamp(f / ftop, 0.0, 1.0)), by + 2 * ts, col);
    }
  }
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glUseProgram(prog_overlay_);
  glUniform2f(glGetUniformLocation(prog_overlay_, "viewport"), float(s_.width), float(s_.height));
  glBindVertexArray(vao_overlay_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_overlay_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * 4), v.data(), GL_STREAM_DRAW);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(v.size() / 6));
  glEnable(GL_DEPTH_TEST);
}

std::array<float, 2> Renderer::project_in(int vi, Vec3f p, Vec3f follow) const {
  const View vw = views().at(static_cast<std::size_t>(vi));
  float view[16], proj[16];
  camera(vw, view, proj, follow);
  float v[4], c[4];
  for (int r = 0; r < 4; ++r) v[r] = view[r] * p.x + view[4 + r] * p.y + view[8 + r] * p.z + view[12 + r];
  for (int r = 0; r < 4; ++r) c[r] = proj[r] * v[0] + proj[4 + r] * v[1] + proj[8 + r] * v[2] + proj[12 + r] * v[3];
  // Into the frame's pixels, rows from the top: the viewport's offset and size.
  return {vw.x + (c[0] / c[3] * 0.5f + 0.5f) * vw.w, (s_.height - vw.y - vw.h) + (0.5f - c[1] / c[3] * 0.5f) * vw.h};
}

// Waits for the frame's pixels in the pixel buffer and maps them; `copy` takes them out
// (RGBA, bottom row first, as glReadPixels leaves them).
template <class Copy>
void Renderer::read_with(Copy&& copy) {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo_);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();  // glReadPixels waits here on some drivers, the map on others
  glReadPixels(0, 0, s_.width, s_.height, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  mark(kRead);
  const auto* p = static_cast<const std::uint8_t*>(glMapBuffer(GL_PIXEL_PACK_BUFFER, GL_READ_ONLY));
  if (!p) throw std::runtime_error("OpenGL: cannot map the pixel buffer");
  const auto t1 = Clock::now();
  copy(p);
  const auto t2 = Clock::now();
  glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  if (frame_timed_)
    read_timing(std::chrono::duration<double, std::milli>(t1 - t0).count(),
                std::chrono::duration<double, std::milli>(t2 - t1).count());
}

void Renderer::read(std::vector<std::uint8_t>& rgb) {
  rgb.resize(static_cast<std::size_t>(s_.width) * s_.height * 3);
  read_with([&](const std::uint8_t* p) { rgba_bottom_up_to_rgb(p, s_.width, s_.height, rgb.data()); });
}

void Renderer::read_bottom_up(std::vector<std::uint8_t>& rgba) {
  rgba.resize(static_cast<std::size_t>(s_.width) * s_.height * 4);
  read_with([&](const std::uint8_t* p) { std::memcpy(rgba.data(), p, rgba.size()); });
}

void Renderer::read_begin() {
  if (reads_pending_ == 2) throw std::logic_error("Renderer::read_begin: two frames pending; read_end first");
  const GLsizeiptr bytes = static_cast<GLsizeiptr>(s_.width) * s_.height * 4;
  if (!film_pbo_[0]) {
    for (GlObject& b : film_pbo_) {
      b = GlObject::make(GlKind::kBuffer);
      glBindBuffer(GL_PIXEL_PACK_BUFFER, b);
      glBufferData(GL_PIXEL_PACK_BUFFER, bytes, nullptr, GL_STREAM_READ);
    }
  }
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, film_pbo_[film_pbo_next_]);
  glReadPixels(0, 0, s_.width, s_.height, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);  // queued, not waited for
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  glFlush();  // the GPU starts on the frame while the run's thread steps on
  film_pbo_next_ ^= 1;
  ++reads_pending_;
  check_gl("read_begin");
}

bool Renderer::read_end(std::vector<std::uint8_t>& rgba) {
  if (reads_pending_ == 0) return false;
  const int oldest = reads_pending_ == 2 ? film_pbo_next_ : film_pbo_next_ ^ 1;
  rgba.resize(static_cast<std::size_t>(s_.width) * s_.height * 4);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, film_pbo_[oldest]);
  const auto* p = static_cast<const std::uint8_t*>(glMapBuffer(GL_PIXEL_PACK_BUFFER, GL_READ_ONLY));
  if (!p) throw std::runtime_error("OpenGL: cannot map the film's pixel buffer");
  std::memcpy(rgba.data(), p, rgba.size());
  glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
  --reads_pending_;
  check_gl("read_end");
  return true;
}

void Renderer::read_timing(double wait_ms, double copy_ms) {
  // The map waited for the frame, so the results are there (GL_QUERY_RESULT would wait too).
  auto at = [](GLuint q) {
    GLuint64 ns = 0;
    glGetQueryObjectui64v(q, GL_QUERY_RESULT, &ns);
    return double(ns) * 1e-6;
  };
  double m[kMarks];
  for (int k = 0; k < kMarks; ++k) m[k] = at(marks_[k]);
  FrameTiming t;
  t.shadow_ms = m[kShadowDone] - m[kStart];
  auto span_ms = [&](Span s) {
    double ms = 0;
    for (int k = 0; k + 1 < span_mark_next_[s]; k += 2) ms += at(span_marks_[s][k + 1]) - at(span_marks_[s][k]);
    return ms;
  };
  t.spheres_ms = span_ms(kSpheres);
  t.bonds_ms = span_ms(kBonds);
  if (compute_spheres_) {  // the spheres' passes after the views
    t.scene_ms = m[kViewsDone] - m[kShadowDone] - t.bonds_ms;
    t.resolve_ms = m[kResolved] - m[kViewsDone] - t.spheres_ms;
  } else {  // the impostors within the views
    t.scene_ms = m[kViewsDone] - m[kShadowDone] - t.spheres_ms - t.bonds_ms;
    t.resolve_ms = m[kResolved] - m[kViewsDone];
  }
  t.overlay_ms = m[kOverlaid] - m[kResolved];
  t.readback_ms = m[kRead] - m[kOverlaid];
  t.gpu_total_ms = m[kRead] - m[kStart];
  t.read_wait_ms = wait_ms;
  t.copy_ms = copy_ms;
  timing_ = t;
  check_gl("timing");
}

}  // namespace icedem::render
