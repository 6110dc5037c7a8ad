#include <cstdio>
#include "app/video.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sim/io/vtk_writer.h"
#include "sim/scene/setup.h"

namespace icedem::app {

RenderSetup render_setup(const scene::SceneDesc& d, const HostState& state) {
  RenderSetup rs;
  const auto& r = d.render;
  const auto& sp = d.sheet.spec;
  // Render coordinates are float, relative to the sheet's initial centre at the waterline.
  rs.origin = {sp.origin.x + 0.5 * sp.length, sp.origin.y + 0.5 * sp.width, d.water.level};
  auto rel = [&](physics::Vec3 p) {
    return render::Vec3f{float(p.x - rs.origin.x), float(p.y - rs.origin.y), float(p.z - rs.origin.z)};
  };
  rs.frame.lo = rel({sp.origin.x, sp.origin.y, d.water.level - sp.thickness});
  rs.frame.hi = rel({sp.origin.x + sp.length, sp.origin.y + sp.width, d.water.level});
  for (const physics::Vec3& t : scene::ice_travels(d)) {  // where the sheet's box can drift
    rs.frame.reach_lo = {std::min(rs.frame.reach_lo.x, float(t.x)), std::min(rs.frame.reach_lo.y, float(t.y)),
                         std::min(rs.frame.reach_lo.z, float(t.z))};
    rs.frame.reach_hi = {std::max(rs.frame.reach_hi.x, float(t.x)), std::max(rs.frame.reach_hi.y, float(t.y)),
                         std::max(rs.frame.reach_hi.z, float(t.z))};
  }
  rs.frame.focus = d.structure.legs.empty() ? rel({sp.origin.x + sp.length, 0, d.water.level})
                                            : rel({d.structure.legs[0].x, d.structure.legs[0].y, d.water.level});
  // The rear legs: all but the front one (the most upstream along the drift); one leg: itself.
  {
    const double a = d.drive.direction_deg * M_PI / 180.0;
    std::size_t front = 0;
    for (std::size_t k = 1; k < d.structure.legs.size(); ++k)
      if (std::cos(a) * d.structure.legs[k].x + std::sin(a) * d.structure.legs[k].y <
          std::cos(a) * d.structure.legs[front].x + std::sin(a) * d.structure.legs[front].y)
        front = k;
    double sx = 0, sy = 0, n = 0, lox = 1e30, hix = -1e30, loy = 1e30, hiy = -1e30;
    for (std::size_t k = 0; k < d.structure.legs.size(); ++k)
      if (k != front || d.structure.legs.size() == 1) {
        const auto& l = d.structure.legs[k];
        sx += l.x, sy += l.y, n += 1;
        lox = std::min(lox, l.x), hix = std::max(hix, l.x), loy = std::min(loy, l.y), hiy = std::max(hiy, l.y);
      }
    rs.frame.rear_focus = n > 0 ? rel({sx / n, sy / n, d.water.level}) : rs.frame.focus;
    rs.frame.rear_span = n > 0 ? float(std::max(10.0, std::hypot(hix - lox, hiy - loy) + 12.0)) : 10.f;
  }
  rs.frame.water_level = 0.f;
  rs.frame.seabed = float(d.structure.reference.z - rs.origin.z);
  for (const auto& l : d.structure.legs) rs.frame.legs.push_back(l.name);
  const io::Mesh m = io::structure_mesh(d.structure);
  for (const auto& v : m.vertices) rs.legs.vertices.push_back(rel(v));
  for (int t : m.triangles) rs.legs.triangles.push_back(static_cast<std::uint32_t>(t));
  for (const auto& b : state.bonds) rs.bond_pairs.insert(rs.bond_pairs.end(), {std::uint32_t(b.i), std::uint32_t(b.j)});
  rs.settings.width = r.width;
  rs.settings.height = r.height;
  rs.settings.camera = render::parse_camera(r.camera);
  rs.settings.layout = render::parse_layout(r.layout);
  rs.settings.color = render::parse_color(r.color);
  rs.settings.samples = r.samples;
  rs.settings.depth_cues = r.depth_cues;
  rs.settings.spheres = render::parse_sphere_draw(r.spheres);
  for (const auto& k : r.keyframes) rs.settings.path.push_back({k.time, rel(k.eye), rel(k.target)});
  // Fixed colour ranges across frames: damage 0..1, speed 0..2 drive speeds, depth 0..2 h.
  if (rs.settings.color == render::ColorMode::kSpeed)
    rs.settings.key_range = {0.f, float(std::max(0.5, 2.0 * d.drive.speed))};
  if (rs.settings.color == render::ColorMode::kDepth) rs.settings.key_range = {0.f, float(2.0 * sp.thickness)};
  return rs;
}

VideoRecorder::VideoRecorder(const scene::SceneDesc& d, const HostState& initial, Stepper& stepper,
                             const std::string& out_dir, bool interop, const std::string& name) {
  const auto& r = d.render;
  render::ContextRequest req;
  if (stepper.backend() == Backend::kCuda) req.cuda_device = 0;  // the device the stepper uses
  ctx_ = std::make_unique<render::EglContext>(req);
  const RenderSetup rs = render_setup(d, initial);
  origin_ = rs.origin;
  mode_ = rs.settings.color;
  renderer_ = std::make_unique<render::Renderer>(rs.settings, rs.frame, rs.legs, initial.size(), rs.bond_pairs);
  fps_ = r.fps;
  // Bonds already broken when the recording starts (a resumed run) are marked as broken at
  // frame 0 and the frame count starts past the fade, so they are not flashed as just broken.
  frame_ = rs.settings.fade_frames + 1.f;
  bonds_.assign(initial.bonds.size(), 0.f);
  bool broken = false;
  for (std::size_t k = 0; k < initial.bond_state.size(); ++k)
    if (initial.bond_state[k].status == physics::kBondBroken) bonds_[k] = 2.f, broken = true;
  if (broken) {
    pos_.assign(4 * initial.size(), 0.f);
    key_.assign(initial.size(), 0.f);
    renderer_->upload(pos_.data(), key_.data(), bonds_.data());
  }
  if (interop && stepper.backend() == Backend::kCuda && render::cuda_gl_interop_available())
    interop_ = std::make_unique<render::CudaGlInterop>(renderer_->position_buffer(), renderer_->color_buffer(),
                                                       renderer_->bond_state_buffer());
  if (out_dir.empty()) return;  // tests: no sink
  if (r.format == "png") {
    output_ = (std::filesystem::path(out_dir) / (name.empty() ? "frames" : name)).string();
    sink_ = std::make_unique<render::AsyncSink>(render::make_png_sink(output_, r.width, r.height));
  } else {
    output_ = (std::filesystem::path(out_dir) / ((name.empty() ? "video" : name) + ".mp4")).string();
    sink_ = std::make_unique<render::AsyncSink>(render::make_mp4_sink(output_, r.width, r.height, r.fps, r.crf));
  }
}

void VideoRecorder::draw(Stepper& stepper) {
  render::Vec3f follow{0.f, 0.f, 0.f};
  if (interop_) {
    // Map once per frame; the kernel writes straight into the GL buffers.
    const render::MappedBuffers m = interop_->map();
    stepper.pack_render({m.pos_radius, m.key, m.bond_state, origin_, mode_, frame_});
    interop_->unmap();
  } else {
    stepper.pack_render_host(pos_, key_, bonds_, origin_, mode_, frame_);
    renderer_->upload(pos_.data(), key_.data(), bonds_.data());
    double cx = 0, cy = 0;
    for (std::size_t i = 0; i < key_.size(); ++i) cx += pos_[4 * i], cy += pos_[4 * i + 1];
    follow = {float(cx / key_.size()), float(cy / key_.size()), 0.f};
  }
  renderer_->draw(stepper.time(), frame_, follow);
}

void VideoRecorder::render_only(Stepper& stepper, std::vector<std::uint8_t>& rgb) {
  draw(stepper);
  renderer_->read(rgb);
}

void VideoRecorder::render_film_frame(Stepper& stepper) {
  draw(stepper);
  renderer_->read_bottom_up(rgba_);
}

void VideoRecorder::set_jam(const JamStats& j, double m) {
  char b[160];
  std::snprintf(b, sizeof b, "JAM: %d floe%s on 2+ legs, %.0f t | between legs %.0f t (broken %.0f t)", j.floes_on_legs,
                j.floes_on_legs == 1 ? "" : "s", m * j.jam_particles / 1e3, m * j.zone_particles / 1e3,
                m * j.zone_broken / 1e3);
  std::string s = b;
  if (j.floes_on_legs == 0) s = s.substr(s.find('|') + 2);
  renderer_->set_status(s, j.floes_on_legs > 0);
}

void VideoRecorder::add_history(const std::vector<LoadSample>& samples) {
  for (const auto& s : samples) {
    std::vector<double> fx;
    for (const auto& l : s.legs) fx.push_back(l.mean_force.x);  // the interval's mean
    renderer_->add_chart_sample(s.time, fx);
  }
}

void VideoRecorder::frame(Stepper& stepper, const std::vector<LoadSample>& samples) {
  add_history(samples);
  draw(stepper);
  renderer_->read_begin();  // this frame's pixels are taken at the next frame, or at finish()
  if (renderer_->reads_pending() == 2 && renderer_->read_end(rgba_))
    sink_->write_bottom_up(rgba_);  // the encoder's thread reads the rows bottom-up; rgba_ comes back reused
  frame_ += 1.f;
}

void VideoRecorder::finish() {
  while (renderer_->read_end(rgba_)) sink_->write_bottom_up(rgba_);  // the last frame
  sink_->finish();
}

}  // namespace icedem::app
