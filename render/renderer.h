#pragma once
// Draws one frame of the ice, its bonds, the legs, water and seabed into an offscreen
// framebuffer, with an overlay (time, colour legend, strip chart of each leg's Fx).
// Particle data arrive in GL buffers: filled by glBufferSubData (upload) or written by a
// CUDA kernel through CUDA-GL interop (the buffer ids are exposed for registration).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "render/frame_sink.h"  // rgba_bottom_up_to_rgb
#include "render/gl_object.h"
#include "sim/render_contract.h"

namespace icedem::render {

struct Vec3f {
  float x, y, z;
};

// Towards the sun, the key light and the shadows' source (not normalised): from downstream
// and from the oblique camera's side, so a leg's shadow falls on the ice coming at it.
inline constexpr Vec3f kSunDirection{0.30f, -0.45f, 0.85f};

struct MeshData {
  std::vector<Vec3f> vertices;  // relative to the scene origin
  std::vector<std::uint32_t> triangles;
};

using ColorMode = render_contract::ColorMode;
using Rect = std::array<float, 4>;  // x0, y0, x1, y1 in pixels from the top left  // what a particle's key holds
                                    // (sim/render_contract.h)
enum class CameraPreset { kTop, kOblique, kSide, kLeg, kFollow, kPath, kRearLegs };
// One view filling the frame, or four: top, oblique, side and the rear legs close up.
enum class Layout { kSingle, kQuad };

struct CameraKey {
  double time;
  Vec3f eye, target;  // relative to the scene origin
};

ColorMode parse_color(const std::string& s);
CameraPreset parse_camera(const std::string& s);
// How the spheres are drawn: by compute passes (every SM of a GPU: its graphics units are few
// on the H100 and H200) or as the graphics pipeline's instanced impostors (cheaper on Mesa's
// llvmpipe, whose compute path costs more a pixel); kAuto takes the impostors on llvmpipe and
// the compute passes elsewhere. Both shade alike (shaders/sphere_shading.glsl).
enum class SphereDraw { kAuto, kCompute, kRaster };

Layout parse_layout(const std::string& s);
SphereDraw parse_sphere_draw(const std::string& s);  // auto | compute | raster

struct SceneFrame {
  Vec3f lo, hi;  // bounds of the ice sheet (initial), relative to the origin
  // How far the ice can drift over the run, per axis (the least and the most of each drift's
  // component, and zero): the sheet's box reaches [lo + reach_lo, hi + reach_hi] during it.
  // The chart is placed off all of that; cameras frame the initial box.
  Vec3f reach_lo{0.f, 0.f, 0.f}, reach_hi{0.f, 0.f, 0.f};
  Vec3f focus;                    // the first leg's axis at the waterline (close-up camera)
  Vec3f rear_focus;               // the rear legs' centre at the waterline (all legs but the front one)
  float rear_span = 10.f;         // their spread (m), for the rear legs' close-up
  float water_level;              // relative z
  float seabed;                   // relative z
  std::vector<std::string> legs;  // names, for the chart
};

struct RenderSettings {
  int width = 1280, height = 720;
  CameraPreset camera = CameraPreset::kOblique;
  Layout layout = Layout::kSingle;
  ColorMode color = ColorMode::kBondState;
  std::array<float, 2> key_range{0.f, 1.f};  // fixed across frames
  float fade_frames = 8.f;                   // frames a just-broken bond stays visible
  std::vector<CameraKey> path;               // kPath: keyframes, interpolated linearly in time
  int samples = 4;                           // multisampling: samples a pixel asked for (1: none)
  bool overlay = true;                       // time, legend, chart and status drawn over the scene
  bool depth_cues = true;                    // the sun's shadows and the water's depth tint and sky
  SphereDraw spheres = SphereDraw::kAuto;
};

// Where the overlay's parts go in the frame (pixels from the top left).
struct OverlayLayout {
  float scale = 1;  // text scale
  Rect time_box{}, color_legend{};
  Rect chart{}, plot{}, legend{};  // zero while there is no chart
  float hidden_ice = 0;            // fraction of the chart's and legend's area over the sheet (shows_sheet)
};

// Where the last frame's time went (Renderer::set_timing): the GPU's time of each pass from
// timestamp queries (GL 3.3's timer queries), and the host's time of the readback's wait and
// of its copy. The passes run one after another on the GPU, so `gpu_total_ms` is their
// sum; `read_wait_ms` is the host's time in read() or read_bottom_up() until the pixels can
// be read (the GPU finishing the frame and copying it out), `copy_ms` the host's copy out of
// the pixel buffer (read(): the row flip into top-row-first RGB; read_bottom_up(): a plain copy).
// (A software rasteriser may run the passes only when the pixels are asked for: its pass
// times then say little, its totals still hold.)
struct FrameTiming {
  double shadow_ms = 0;    // the sun's depth (depth cues on)
  double spheres_ms = 0;   // the compute passes' depth and nearest sphere, or the impostors; every view
  double bonds_ms = 0;     // the bonds' cull and lines, every view
  double scene_ms = 0;     // the rest of the graphics pipeline's views: seabed, legs (the water with impostors)
  double resolve_ms = 0;   // each pixel shaded (spheres, water) and resolved by compute, or the resolving blit
  double overlay_ms = 0;   // chart, legends, text
  double readback_ms = 0;  // glReadPixels into the pixel buffer
  double gpu_total_ms = 0;
  double read_wait_ms = 0;
  double copy_ms = 0;
};

class Renderer {
 public:
  Renderer(const RenderSettings& s, const SceneFrame& scene, const MeshData& legs, std::size_t particles,
           const std::vector<std::uint32_t>& bond_pairs);
  ~Renderer() = default;
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // GL buffer names, for CUDA-GL interop: float4 (x, y, z, radius) per particle, float colour
  // key per particle, float state per bond (see shaders/bond.frag).
  unsigned position_buffer() const { return vbo_pos_; }
  unsigned color_buffer() const { return vbo_key_; }
  unsigned bond_state_buffer() const { return tbo_buf_; }

  void upload(const float* pos_radius, const float* keys, const float* bond_state);
  // A line of text under the time (empty: none), on red when `alert`.
  void set_status(const std::string& text, bool alert) {
    status_ = text;
    status_alert_ = alert;
  }
  // Leg Fx samples for the strip chart (N), one value a leg.
  void add_chart_sample(double time, const std::vector<double>& fx);
  // Renders into the framebuffer; `follow` recentres the follow camera.
  void draw(double time, float frame, Vec3f follow_center);
  // Reads the frame (RGB, top row first) into `rgb` (width * height * 3).
  void read(std::vector<std::uint8_t>& rgb);
  // Reads the frame as the GL leaves it (RGBA, bottom row first, width * height * 4) into
  // `rgba`: a plain copy, for the sinks that read rows bottom-up (FrameSink::write_bottom_up).
  void read_bottom_up(std::vector<std::uint8_t>& rgba);
  // A film's readback, a frame behind, so that the run's thread never waits for the GPU to
  // finish a frame: read_begin() starts copying the frame just drawn into one of two pixel
  // buffers and returns at once; read_end(rgba) takes the oldest begun frame's pixels (as
  // read_bottom_up leaves them), which a frame later are long there, and returns false when
  // none is pending. At most two are pending: a third read_begin() throws.
  void read_begin();
  bool read_end(std::vector<std::uint8_t>& rgba);
  int reads_pending() const { return reads_pending_; }
  // Times the passes of each frame from now on (false: stops). Throws where the context has no
  // timer queries. The pixels do not change; the queries' results are read once the frame's
  // readback has waited for the GPU anyway.
  void set_timing(bool on);
  // The last frame's timing (after read(); zeros before the first timed frame).
  const FrameTiming& timing() const { return timing_; }

  // Pixel (column, row from the top) where a point (relative to the origin) appears, in the
  // first view (single layout: the frame) or in view `v` of the layout.
  std::array<float, 2> project(Vec3f p, Vec3f follow = {0, 0, 0}) const { return project_in(0, p, follow); }
  // Whether the frame's pixel (x, y), rows from the top, shows where the ice can be over the
  // run (SceneFrame's box with its reach) in the view it falls in: its ray meets that box in
  // front of the camera. The chart goes where it hides the least of it.
  bool shows_sheet(float x, float y, Vec3f follow) const;
  std::array<float, 2> project_in(int v, Vec3f p, Vec3f follow = {0, 0, 0}) const;
  // The layout's views: camera and viewport (pixels, GL's origin at the bottom left).
  struct View {
    CameraPreset camera;
    int x, y, w, h;
  };
  std::vector<View> views() const;

  int width() const { return s_.width; }
  int height() const { return s_.height; }
  // Samples a pixel the frames are drawn with: the request, capped by what the context offers.
  int samples() const { return samples_; }
  // Whether the spheres are drawn by the compute passes (else as impostors): the setting,
  // kAuto resolved for this context.
  bool compute_spheres() const { return compute_spheres_; }
  // The overlay's layout of the last frame drawn.
  const OverlayLayout& overlay_layout() const { return layout_; }

 private:
  void camera(const View& v, float view[16], float proj[16], Vec3f follow) const;
  // A view's matrices and the sun's direction in its view space.
  struct ViewMatrices {
    float view[16], proj[16], view_inv[16], light_from_view[16], light_dir[3];
  };
  ViewMatrices view_matrices(const View& v, Vec3f follow) const;
  // Uses `prog` and sets the view's uniforms it has (matrices, sun, shadow map, water).
  void view_uniforms(unsigned prog, const ViewMatrices& m) const;
  // What the graphics pipeline draws of a view: seabed, legs, bonds' lines.
  void draw_view(const View& v, float frame, Vec3f follow);
  // The spheres of a view, by compute: their samples' depth and nearest sphere.
  void splat_view(const View& v, Vec3f follow);
  // A view's pixels: spheres shaded, water laid over, samples resolved into fbo_'s colour.
  void shade_view(const View& v, Vec3f follow);
  // The compute passes of every view (compute_spheres_).
  void draw_spheres(Vec3f follow);
  // The spheres' shadow by compute into shadow_buf_, over the legs' depth (compute_spheres_).
  void shadow_spheres();
  // The bonds' buffer textures and their uniforms (frame, fade) for `prog`, in use: the cull
  // and the lines read the same inputs.
  void bond_inputs(unsigned prog, float frame);
  double time_ = 0;
  void draw_overlay(double time, Vec3f follow);
  OverlayLayout layout_overlay(Vec3f follow) const;
  // A view's camera as shows_sheet needs it: its viewport's top row, the inverse of its view
  // matrix, and the perspective's x and y scales.
  struct ViewRays {
    View v;
    float top = 0, inv[16] = {}, px = 1, py = 1;
  };
  std::vector<ViewRays> view_rays(Vec3f follow) const;
  bool sees_ice(const std::vector<ViewRays>& views, float x, float y) const;
  OverlayLayout layout_;
  RenderSettings s_;
  SceneFrame scene_;
  std::size_t n_, nbonds_, ntri_;
  int samples_ = 1;
  bool compute_spheres_ = true;
  // GL objects, deleted in reverse order when the renderer goes (or its constructor throws).
  // The graphics pipeline draws the seabed, the legs and the bonds' lines into the scene's
  // framebuffer (multisampled where samples_ > 1). With compute spheres, compute passes then
  // ray-cast the spheres into each sample's depth and nearest sphere (sphere_clear,
  // sphere_splat) and shade each pixel, the water laid over it, into fbo_'s colour
  // (sphere_shade); else the pipeline draws the impostors and the water too, and the scene is
  // resolved into fbo_ by a blit. The overlay is drawn there, unsampled (crisp text, exact
  // colours), before readback.
  GlObject fbo_, color_tex_, depth_rb_;
  GlObject scene_fbo_, scene_color_tex_, scene_depth_tex_;
  GlObject prog_sphere_clear_, prog_sphere_splat_, prog_sphere_shade_, splat_depth_buf_, splat_nearest_buf_;
  float sample_pos_[16] = {};  // the scene framebuffer's sample positions in the pixel
  float water_rect_[4] = {};   // the water quad's extent in the scene (x0, y0, x1, y1)
  GlObject prog_bond_cull_, bond_drawn_buf_, bond_drawn_tex_,
      bond_draw_cmd_buf_;  // the bonds a frame draws (bond_cull.comp)
  GlObject prog_bond_, prog_mesh_, prog_overlay_, prog_shadow_sphere_, prog_shadow_mesh_;
  GlObject prog_sphere_, prog_water_;  // the raster way: impostors, the water's surface
  GlObject shadow_tex_, shadow_fbo_;
  GlObject prog_shadow_clear_, prog_shadow_splat_, shadow_buf_;  // the shadow map by compute (spheres by compute)
  int shadow_size_ = 2048;
  float light_view_[16] = {}, light_proj_[16] = {};
  GlObject vbo_pos_, vbo_key_, bond_pairs_buf_, tbo_buf_, tbo_tex_, bond_pairs_tex_, pos_tex_;
  GlObject vbo_mesh_, ebo_mesh_, vbo_quad_, vbo_overlay_, pbo_;
  GlObject film_pbo_[2];  // read_begin's pixel buffers, made at its first call
  int film_pbo_next_ = 0, reads_pending_ = 0;
  GlObject vao_sphere_, vao_bond_, vao_mesh_, vao_quad_, vao_overlay_;
  std::string status_;
  bool status_alert_ = false;
  std::vector<double> chart_t_;
  std::vector<std::vector<double>> chart_fx_;
  // Timestamps of a timed frame, in the order of the marks below (kMarks).
  enum Mark { kStart, kShadowDone, kViewsDone, kResolved, kOverlaid, kRead, kMarks };
  void mark(Mark m);
  // Passes timed within each view (their sum over the views): a begin and an end a view.
  enum Span { kSpheres, kBonds, kSpans };
  void span_mark(Span s, bool begin);
  template <class Copy>
  void read_with(Copy&& copy);
  void read_timing(double wait_ms, double copy_ms);
  bool timing_on_ = false, frame_timed_ = false;
  std::vector<GlObject> marks_;               // kMarks
  std::vector<GlObject> span_marks_[kSpans];  // two a view
  int span_mark_next_[kSpans] = {};
  FrameTiming timing_;
};

}  // namespace icedem::render
