#include "render/renderer.h"

#include <epoxy/gl.h>
#include <stb/stb_easy_font.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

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
  throw std::invalid_argument("unknown camera '" + s + "' (top, oblique, side, leg, follow, path)");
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

GlObject program(const char* vs, const char* fs, const char* name) {
  GlObject p = GlObject::make(GlKind::kProgram);
  {
    const GlObject a = compile(GL_VERTEX_SHADER, vs, name), b = compile(GL_FRAGMENT_SHADER, fs, name);
    glAttachShader(p, a);
    glAttachShader(p, b);
    glLinkProgram(p);
  }  // the shaders go once linked
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("program ") + name + ": " + log);
  }
  return p;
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
  fbo_ = GlObject::make(GlKind::kFramebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  color_rb_ = GlObject::make(GlKind::kRenderbuffer);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, s.width, s.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb_);
  depth_rb_ = GlObject::make(GlKind::kRenderbuffer);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, s.width, s.height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
    throw std::runtime_error("OpenGL: framebuffer incomplete");

  prog_sphere_ = program(shaders::sphere_vert, shaders::sphere_frag, "sphere");
  prog_bond_ = program(shaders::bond_vert, shaders::bond_frag, "bond");
  prog_mesh_ = program(shaders::mesh_vert, shaders::mesh_frag, "mesh");
  prog_overlay_ = program(shaders::overlay_vert, shaders::overlay_frag, "overlay");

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

  // Bonds: the same position buffer, per vertex, indexed by the bond pairs.
  vao_bond_ = GlObject::make(GlKind::kVertexArray);
  glBindVertexArray(vao_bond_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_pos_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, 16, nullptr);
  ebo_bond_ = GlObject::make(GlKind::kBuffer);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo_bond_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(bond_pairs.size() * 4), bond_pairs.data(),
               GL_STATIC_DRAW);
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

void Renderer::camera(float view[16], float proj[16], Vec3f follow) const {
  const V3 lo{scene_.lo.x, scene_.lo.y, scene_.lo.z}, hi{scene_.hi.x, scene_.hi.y, scene_.hi.z};
  const float ext = std::max({hi.x - lo.x, hi.y - lo.y, 4.f});
  V3 c{0.5f * (lo.x + hi.x), 0.5f * (lo.y + hi.y), scene_.water_level};
  // Frame the ice and the legs: the centre lies between the sheet and the first leg.
  c.x = 0.5f * (c.x + scene_.focus.x);
  const float span = std::max(ext, std::abs(scene_.focus.x - lo.x) + 2.f);
  V3 eye, up{0, 0, 1};
  switch (s_.camera) {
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
  if (s_.camera == CameraPreset::kTop) up = {0, 1, 0};
  look_at(view, eye, c, up);
  perspective(proj, 45.f * 3.14159265f / 180.f, float(s_.width) / s_.height, 0.5f, 10.f * span + 100.f);
}

void Renderer::draw(double time, float frame, Vec3f follow) {
  time_ = time;
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, s_.width, s_.height);
  glClearColor(0.55f, 0.68f, 0.80f, 1.f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  float view[16], proj[16];
  camera(view, proj, follow);
  // Light from above-left, in view space.
  const V3 lw = nrm(V3{-0.4f, -0.3f, 1.f});
  const V3 lv =
      nrm(V3{view[0] * lw.x + view[4] * lw.y + view[8] * lw.z, view[1] * lw.x + view[5] * lw.y + view[9] * lw.z,
             view[2] * lw.x + view[6] * lw.y + view[10] * lw.z});
  auto common = [&](GLuint p) {
    glUseProgram(p);
    glUniformMatrix4fv(glGetUniformLocation(p, "view"), 1, GL_FALSE, view);
    glUniformMatrix4fv(glGetUniformLocation(p, "proj"), 1, GL_FALSE, proj);
    const GLint l = glGetUniformLocation(p, "light_dir");
    if (l >= 0) glUniform3f(l, lv.x, lv.y, lv.z);
  };
  // Seabed, legs.
  common(prog_mesh_);
  glBindVertexArray(vao_quad_);
  glUniform4f(glGetUniformLocation(prog_mesh_, "color"), 0.45f, 0.40f, 0.30f, 1.f);
  glDrawArrays(GL_TRIANGLES, 6, 6);
  glBindVertexArray(vao_mesh_);
  glUniform4f(glGetUniformLocation(prog_mesh_, "color"), 0.95f, 0.72f, 0.15f, 1.f);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(ntri_ * 3), GL_UNSIGNED_INT, nullptr);
  // Spheres.
  common(prog_sphere_);
  glUniform1i(glGetUniformLocation(prog_sphere_, "color_mode"), static_cast<int>(s_.color));
  glUniform2f(glGetUniformLocation(prog_sphere_, "key_range"), s_.key_range[0], s_.key_range[1]);
  glBindVertexArray(vao_sphere_);
  glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, static_cast<GLsizei>(n_));
  // Bonds, drawn over the spheres' upper halves (depth test against the spheres).
  if (nbonds_) {
    common(prog_bond_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_BUFFER, tbo_tex_);
    glUniform1i(glGetUniformLocation(prog_bond_, "bond_state"), 0);
    glUniform1f(glGetUniformLocation(prog_bond_, "frame"), frame);
    glUniform1f(glGetUniformLocation(prog_bond_, "fade_frames"), s_.fade_frames);
    glBindVertexArray(vao_bond_);
    glLineWidth(1.5f);
    glDepthFunc(GL_LEQUAL);
    glDrawElements(GL_LINES, static_cast<GLsizei>(nbonds_ * 2), GL_UNSIGNED_INT, nullptr);
    glDepthFunc(GL_LESS);
  }
  // Water: translucent, after the opaque scene.
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  common(prog_mesh_);
  glBindVertexArray(vao_quad_);
  glUniform4f(glGetUniformLocation(prog_mesh_, "color"), 0.10f, 0.30f, 0.55f, 0.55f);
  glDrawArrays(GL_TRIANGLES, 0, 6);
  glDepthMask(GL_TRUE);
  draw_overlay(time);
  glBindVertexArray(0);
  check_gl("draw");
}

void Renderer::draw_overlay(double time) {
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
      quad(x + scale * p[0], y + scale * p[1], x + scale * p[8], y + scale * p[9], c);
    }
  };
  const float sc = std::max(1.5f, s_.height / 360.f);
  char tbuf[64];
  std::snprintf(tbuf, sizeof tbuf, "t = %.2f s", time);
  quad(8, 8, 8 + 95 * sc, 8 + 12 * sc, {0, 0, 0, 0.45f});
  text(12, 10, tbuf, sc, {1, 1, 1, 1});

  // Legend of the colour mode.
  const char* names[] = {"bond state: intact -> broken", "floe", "speed", "depth"};
  const float lx = 8, ly = s_.height - 30 * sc;
  quad(lx, ly - 4, lx + 180 * sc, ly + 22 * sc, {0, 0, 0, 0.45f});
  text(lx + 4, ly, names[static_cast<int>(s_.color)], sc * 0.8f, {1, 1, 1, 1});
  for (int k = 0; k < 20; ++k) {
    const float t = k / 19.f;
    std::array<float, 4> c = t < 0.5f ? std::array<float, 4>{0.86f + (0.98f - 0.86f) * 2 * t, 0.92f - 0.12f * 2 * t,
                                                             0.97f - 0.72f * 2 * t, 1}
                                      : std::array<float, 4>{0.98f - 0.13f * (2 * t - 1), 0.80f - 0.68f * (2 * t - 1),
                                                             0.25f - 0.15f * (2 * t - 1), 1};
    quad(lx + 4 + k * 8 * sc, ly + 10 * sc, lx + 4 + (k + 1) * 8 * sc, ly + 18 * sc, c);
  }
  // Status line (jamming) above the legend, clear of the strip chart.
  if (!status_.empty()) {
    const float w = 6.0f * sc * static_cast<float>(status_.size()) * 0.8f + 10, y = ly - 18 * sc;
    quad(lx, y, lx + w, y + 12 * sc,
         status_alert_ ? std::array<float, 4>{0.75f, 0.05f, 0.05f, 0.8f} : std::array<float, 4>{0, 0, 0, 0.45f});
    text(lx + 4, y + 2, status_, sc * 0.8f, {1, 1, 1, 1});
  }
  // Strip chart of each leg's Fx over the last 10 s (0 .. running maximum).
  if (!chart_t_.empty() && !chart_fx_.empty()) {
    const float w = s_.width * 0.32f, h = s_.height * 0.18f, x0 = s_.width - w - 10, y0 = 10;
    quad(x0, y0, x0 + w, y0 + h, {0, 0, 0, 0.45f});
    double fmax = 1.0;
    for (const auto& f : chart_fx_)
      for (double x : f) fmax = std::max(fmax, x);
    const double t1 = chart_t_.back(), t0 = std::max(0.0, t1 - 10.0);
    const std::array<std::array<float, 4>, 4> cols{
        {{1, 0.3f, 0.3f, 1}, {0.3f, 1, 0.3f, 1}, {0.4f, 0.6f, 1, 1}, {1, 1, 0.3f, 1}}};
    for (std::size_t l = 0; l < chart_fx_.size(); ++l)
      for (std::size_t k = 1; k < chart_t_.size(); ++k) {
        if (chart_t_[k] < t0) continue;
        const float xa = x0 + w * float((chart_t_[k - 1] - t0) / std::max(1e-9, t1 - t0 > 10 ? 10.0 : 10.0));
        const float xb = x0 + w * float((chart_t_[k] - t0) / 10.0);
        const float ya = y0 + h - h * float(std::max(0.0, chart_fx_[l][k - 1]) / fmax);
        const float yb = y0 + h - h * float(std::max(0.0, chart_fx_[l][k]) / fmax);
        quad(std::min(xa, xb), std::min(ya, yb) - 1, std::max(xa, xb) + 1, std::max(ya, yb) + 1, cols[l % 4]);
      }
    char lb[96];
    std::snprintf(lb, sizeof lb, "Fx, max %.0f kN", fmax / 1e3);
    text(x0 + 4, y0 + 2, lb, sc * 0.8f, {1, 1, 1, 1});
    for (std::size_t l = 0; l < scene_.legs.size() && l < 4; ++l)
      text(x0 + 4 + 60 * sc * l, y0 + h - 10 * sc, scene_.legs[l], sc * 0.7f, cols[l % 4]);
  }
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glUseProgram(prog_overlay_);
  glUniform2f(glGetUniformLocation(prog_overlay_, "viewport"), float(s_.width), float(s_.height));
  glBindVertexArray(vao_overlay_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_overlay_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(v.size() * 4), v.data(), GL_STREAM_DRAW);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(v.size() / 6));
  glEnable(GL_DEPTH_TEST);
}

std::array<float, 2> Renderer::project(Vec3f p, Vec3f follow) const {
  float view[16], proj[16];
  camera(view, proj, follow);
  float v[4], c[4];
  for (int r = 0; r < 4; ++r) v[r] = view[r] * p.x + view[4 + r] * p.y + view[8 + r] * p.z + view[12 + r];
  for (int r = 0; r < 4; ++r) c[r] = proj[r] * v[0] + proj[4 + r] * v[1] + proj[8 + r] * v[2] + proj[12 + r] * v[3];
  return {(c[0] / c[3] * 0.5f + 0.5f) * s_.width, (0.5f - c[1] / c[3] * 0.5f) * s_.height};
}

void Renderer::read(std::vector<std::uint8_t>& rgb) {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo_);
  glReadPixels(0, 0, s_.width, s_.height, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  const auto* p = static_cast<const std::uint8_t*>(glMapBuffer(GL_PIXEL_PACK_BUFFER, GL_READ_ONLY));
  if (!p) throw std::runtime_error("OpenGL: cannot map the pixel buffer");
  rgb.resize(static_cast<std::size_t>(s_.width) * s_.height * 3);
  // glReadPixels starts at the bottom row: flip while dropping alpha.
  for (int y = 0; y < s_.height; ++y) {
    const std::uint8_t* src = p + static_cast<std::size_t>(s_.height - 1 - y) * s_.width * 4;
    std::uint8_t* dst = rgb.data() + static_cast<std::size_t>(y) * s_.width * 3;
    for (int x = 0; x < s_.width; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
  glUnmapBuffer(GL_PIXEL_PACK_BUFFER);
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
}

}  // namespace icedem::render
