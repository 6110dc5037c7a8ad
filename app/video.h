#pragma once
// Renders a run while it steps: the EGL context, the renderer and the frame sink, fed from the
// stepper each frame (the upload path: pack on the stepper's device, copy to the host,
// glBufferSubData).
#include <memory>
#include <string>
#include <vector>

#include "render/cuda_interop.h"
#include "render/egl_context.h"
#include "render/frame_sink.h"
#include "render/renderer.h"
#include "sim/backend/stepper.h"
#include "sim/scene/scene.h"

namespace icedem::app {

// Everything the renderer needs from a scene: frame bounds, leg meshes, bond pairs and the
// settings of its [render] table, in float coordinates relative to `origin`.
struct RenderSetup {
  render::SceneFrame frame;
  render::MeshData legs;
  render::RenderSettings settings;
  std::vector<std::uint32_t> bond_pairs;
  physics::Vec3 origin;
};
RenderSetup render_setup(const scene::SceneDesc& d, const HostState& state);

class VideoRecorder {
 public:
  // interop: on the CUDA backend, write render data through CUDA-GL interop (else upload).
  // name: the file (name.mp4) or folder (PNG frames) in out_dir. `initial`: the state the
  // recording starts from (its broken bonds are not shown as just broken).
  VideoRecorder(const scene::SceneDesc& d, const HostState& initial, Stepper& stepper, const std::string& out_dir,
                bool interop = true, const std::string& name = "");
  // Renders the current state into `rgb` (RGB, top row first) without writing it to the sink (tests).
  void render_only(Stepper& stepper, std::vector<std::uint8_t>& rgb);
  // Renders the current state as a film's frame takes it, into the recorder's own buffer (RGBA,
  // bottom row first), waiting for its pixels, without writing it: the frame's whole cost
  // (bench --render). frame() takes the same pixels a frame later, without waiting.
  void render_film_frame(Stepper& stepper);
  bool uses_interop() const { return interop_ != nullptr; }
  // Draws the film's next frame and starts its readback; the frame before it goes to the sink
  // (Renderer::read_begin). finish() writes the last.
  void frame(Stepper& stepper, const std::vector<LoadSample>& new_samples);
  // Load samples from before this recording (a resumed run's earlier part) for the chart.
  void add_history(const std::vector<LoadSample>& samples);
  // The overlay's status line from the latest jamming count (shown from the next frame).
  void set_jam(const JamStats& j, double particle_mass);
  void finish();
  const std::string& context_description() const { return ctx_->description(); }
  int samples() const { return renderer_->samples(); }                   // multisampling in use
  bool compute_spheres() const { return renderer_->compute_spheres(); }  // else impostors
  // Times each frame's passes (bench --render; docs/performance.md): render::Renderer::set_timing.
  void set_timing(bool on) { renderer_->set_timing(on); }
  const render::FrameTiming& timing() const { return renderer_->timing(); }
  const std::string& output() const { return output_; }
  double frame_interval() const { return 1.0 / fps_; }

 private:
  std::unique_ptr<render::EglContext> ctx_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::FrameSink> sink_;
  std::unique_ptr<render::CudaGlInterop> interop_;
  void draw(Stepper& stepper);
  physics::Vec3 origin_;
  render_contract::ColorMode mode_;
  double fps_;
  float frame_ = 0;
  std::string output_;
  std::vector<float> pos_, key_, bonds_;
  std::vector<std::uint8_t> rgba_;  // the film's frame, RGBA bottom row first (the sink may swap it)
};

}  // namespace icedem::app
