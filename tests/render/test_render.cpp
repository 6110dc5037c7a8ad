// Claims about the renderer on whatever EGL this machine has (llvmpipe here, label gl):
// a fixed state renders within tolerance of the reference image; intact and just-broken
// bonds have their colours; the camera presets frame the legs; MP4 files decode with the
// right frame count, duration, size and codec.
#include <gtest/gtest.h>
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>

#include "render/egl_context.h"
#include "render/frame_sink.h"
#include "render/renderer.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

using namespace icedem::render;

namespace {

std::unique_ptr<EglContext> context() {
  try {
    return std::make_unique<EglContext>(ContextRequest{});
  } catch (const std::exception& e) {
    return nullptr;
  }
}

// A 6 x 4 patch of particles, two of them pulled apart so that their bonds show as lines.
struct Patch {
  std::vector<float> pos, key, bond;
  std::vector<std::uint32_t> pairs;
  MeshData leg;
  SceneFrame scene;
};

Patch make_patch() {
  Patch p;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 6; ++i) {
      p.pos.insert(p.pos.end(), {float(i * 0.25 - 0.625), float(j * 0.25 - 0.375), -0.1f, 0.125f});
      p.key.push_back(float(i) / 5.f);
    }
  // Two loose particles well apart, bonded to the patch: one intact bond, one just broken.
  p.pos.insert(p.pos.end(), {-0.6f, 1.6f, -0.1f, 0.125f});
  p.pos.insert(p.pos.end(), {0.6f, 1.6f, -0.1f, 0.125f});
  p.key.insert(p.key.end(), {0.f, 0.f});
  p.pairs = {18, 24, 23, 25};
  p.bond = {0.0f, 2.0f + 3.0f};  // intact (damage 0); broken at frame 3
  // A cylinder leg of radius 0.4 at (1.6, 0).
  const int seg = 24;
  for (int k = 0; k < seg; ++k) {
    const float a = 2 * 3.14159265f * k / seg;
    p.leg.vertices.push_back({1.6f + 0.4f * std::cos(a), 0.4f * std::sin(a), -3.f});
    p.leg.vertices.push_back({1.6f + 0.4f * std::cos(a), 0.4f * std::sin(a), 3.f});
  }
  for (int k = 0; k < seg; ++k) {
    const std::uint32_t a0 = 2 * k, b0 = a0 + 1, a1 = 2 * ((k + 1) % seg), b1 = a1 + 1;
    p.leg.triangles.insert(p.leg.triangles.end(), {a0, a1, b1, a0, b1, b0});
  }
  p.scene.lo = {-0.75f, -0.5f, -0.25f};
  p.scene.hi = {0.75f, 1.75f, 0.f};
  p.scene.focus = {1.6f, 0.f, 0.f};
  p.scene.water_level = -0.3f;
  p.scene.seabed = -3.f;
  p.scene.legs = {"leg"};
  return p;
}

std::vector<std::uint8_t> render(const Patch& p, CameraPreset cam, float frame, Renderer** out = nullptr,
                                 std::unique_ptr<Renderer>* keep = nullptr, SphereDraw spheres = SphereDraw::kAuto) {
  RenderSettings s;
  s.width = 320;
  s.height = 240;
  s.camera = cam;
  s.spheres = spheres;
  auto r = std::make_unique<Renderer>(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r->upload(p.pos.data(), p.key.data(), p.bond.data());
  r->draw(1.0, frame, {0, 0, 0});
  std::vector<std::uint8_t> rgb;
  r->read(rgb);
  if (out) *out = r.get();
  if (keep) *keep = std::move(r);
  return rgb;
}

// The patch for the quad layout: its rear legs' close-up looks at the leg too.
Patch make_quad_patch() {
  Patch p = make_patch();
  p.scene.rear_focus = p.scene.focus;
  return p;
}

RenderSettings quad_settings(int width, int height) {
  RenderSettings s;
  s.width = width;
  s.height = height;
  s.layout = Layout::kQuad;
  return s;
}

std::array<int, 3> pixel(const std::vector<std::uint8_t>& rgb, int w, std::array<float, 2> px) {
  const int x = static_cast<int>(px[0]), y = static_cast<int>(px[1]);
  const std::size_t o = (static_cast<std::size_t>(y) * w + x) * 3;
  return {rgb[o], rgb[o + 1], rgb[o + 2]};
}

// Two frames' difference: the mean over channels (of 255) and the share of channels off by
// more than 40 (the reference image's tolerance: drivers differ in rasterisation details).
std::pair<double, double> image_difference(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) {
  double sum = 0;
  std::size_t off = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const int d = std::abs(int(a[k]) - int(b[k]));
    sum += d;
    off += d > 40;
  }
  return {sum / n, double(off) / n};
}

}  // namespace

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ctx_ = context();
    if (!ctx_) GTEST_SKIP() << "no EGL context on this machine";
  }
  // ShadowsAndTheWaterDepthTint's claims with the spheres drawn one way.
  void shadows_and_water_tint(SphereDraw way);
  std::unique_ptr<EglContext> ctx_;
};

TEST_F(RenderTest, SmallStateMatchesReferenceImage) {
  const Patch p = make_patch();
  const auto rgb = render(p, CameraPreset::kTop, 4.f);
  const char* env = std::getenv("ICEDEM_GOLDEN_DIR");  // the reference where the tree was copied
  const std::string ref = std::string(env ? env : ICEDEM_GOLDEN_DIR) + "/render_small.png";
  if (std::getenv("ICEDEM_UPDATE_GOLDEN")) stbi_write_png(ref.c_str(), 320, 240, 3, rgb.data(), 320 * 3);
  int w = 0, h = 0, c = 0;
  unsigned char* img = stbi_load(ref.c_str(), &w, &h, &c, 3);
  ASSERT_NE(img, nullptr) << "missing reference " << ref;
  ASSERT_EQ(w, 320);
  ASSERT_EQ(h, 240);
  const auto [mean, off] = image_difference(rgb.data(), img, rgb.size());
  stbi_image_free(img);
  // Drivers differ in rasterisation details: mean error under 3/255, under 1% of channels off by > 40.
  EXPECT_LT(mean, 3.0);
  EXPECT_LT(off, 0.01);
}

TEST_F(RenderTest, IntactAndJustBrokenBondColours) {
  const Patch p = make_patch();
  Renderer* r = nullptr;
  std::unique_ptr<Renderer> keep;
  const auto rgb = render(p, CameraPreset::kTop, 4.f, &r, &keep);
  // Midpoints of the two bonds, between the patch and the loose particles.
  auto mid = [&](int a, int b) {
    return Vec3f{0.5f * (p.pos[4 * a] + p.pos[4 * b]), 0.5f * (p.pos[4 * a + 1] + p.pos[4 * b + 1]), -0.1f};
  };
  const auto intact = pixel(rgb, 320, r->project(mid(18, 24)));
  const auto broken = pixel(rgb, 320, r->project(mid(23, 25)));
  // Intact, undamaged: blue (0.20, 0.45, 0.85). Just broken: magenta (1, 0, 1).
  EXPECT_GT(intact[2], intact[0] + 60) << intact[0] << " " << intact[1] << " " << intact[2];
  EXPECT_GT(broken[0], 200) << broken[0] << " " << broken[1] << " " << broken[2];
  EXPECT_GT(broken[2], 200);
  EXPECT_LT(broken[1], 60);
  // Long after breaking the bond is gone: the pixel is background (no magenta).
  const auto later = render(p, CameraPreset::kTop, 100.f);
  const auto gone = pixel(later, 320, r->project(mid(23, 25)));
  EXPECT_FALSE(gone[0] > 200 && gone[2] > 200 && gone[1] < 60);
}

// A bond between touching particles lies inside the two spheres (every point of it within a
// radius of one centre), so it is not drawn (shaders/bond_cull.comp): the patch with bonds between
// all its touching neighbours, intact, softening and just broken, renders the frame of the
// patch without them, pixel for pixel, from every preset; its bonds across gaps still show
// (IntactAndJustBrokenBondColours).
TEST_F(RenderTest, BondsHiddenInsideTheirSpheresAreNotDrawn) {
  const Patch bare = make_patch();
  Patch bonded = bare;
  int added = 0;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 6; ++i) {
      const auto a = static_cast<std::uint32_t>(j * 6 + i);
      const float state = added % 3 == 0   ? 0.4f
                          : added % 3 == 1 ? 1.5f
                                           : 2.0f + 3.0f;  // intact, softening, just broken
      if (i + 1 < 6) bonded.pairs.insert(bonded.pairs.end(), {a, a + 1}), bonded.bond.push_back(state), ++added;
      if (j + 1 < 4) bonded.pairs.insert(bonded.pairs.end(), {a, a + 6}), bonded.bond.push_back(state), ++added;
    }
  ASSERT_EQ(added, 38);  // 4 rows of 5 and 6 columns of 3
  for (CameraPreset cam : {CameraPreset::kTop, CameraPreset::kOblique, CameraPreset::kSide}) {
    const auto with = render(bonded, cam, 4.f), without = render(bare, cam, 4.f);
    ASSERT_EQ(with.size(), without.size());
    std::size_t differ = 0;
    for (std::size_t k = 0; k < with.size(); k += 3)
      differ += with[k] != without[k] || with[k + 1] != without[k + 1] || with[k + 2] != without[k + 2];
    EXPECT_EQ(differ, 0u) << "camera preset " << static_cast<int>(cam);
  }
}

TEST_F(RenderTest, CameraPresetsFrameTheLegs) {
  const Patch p = make_patch();
  for (CameraPreset cam : {CameraPreset::kTop, CameraPreset::kOblique, CameraPreset::kSide, CameraPreset::kLeg}) {
    Renderer* r = nullptr;
    std::unique_ptr<Renderer> keep;
    const auto rgb = render(p, cam, 0.f, &r, &keep);
    const auto px = r->project({1.6f, 0.f, 0.5f});
    EXPECT_GT(px[0], 0);
    EXPECT_LT(px[0], 320);
    EXPECT_GT(px[1], 0);
    EXPECT_LT(px[1], 240);
    // The leg's steel yellow covers part of the frame.
    std::size_t yellow = 0;
    for (std::size_t k = 0; k < rgb.size(); k += 3) yellow += rgb[k] > 120 && rgb[k + 1] > 80 && rgb[k + 2] < 70;
    EXPECT_GT(yellow, 100u) << "camera preset " << static_cast<int>(cam);
  }
}

// The MP4 decodes with libavformat: 30 frames, 1 s at 30 fps, 320 x 240, H.264, yuv420p.
TEST(Mp4Sink, DecodesWithExpectedStreamProperties) {
  const std::string path = (std::filesystem::temp_directory_path() / "icedem_test.mp4").string();
  {
    AsyncSink sink(make_mp4_sink(path, 320, 240, 30.0, 23));
    std::vector<std::uint8_t> rgb(320 * 240 * 3);
    for (int f = 0; f < 30; ++f) {
      for (std::size_t k = 0; k < rgb.size(); ++k) rgb[k] = static_cast<std::uint8_t>((k / 3 + 8 * f) % 256);
      sink.write(rgb);
    }
    sink.finish();
  }
  AVFormatContext* fmt = nullptr;
  ASSERT_EQ(avformat_open_input(&fmt, path.c_str(), nullptr, nullptr), 0);
  ASSERT_GE(avformat_find_stream_info(fmt, nullptr), 0);
  const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  ASSERT_GE(si, 0);
  const AVStream* st = fmt->streams[si];
  EXPECT_EQ(st->codecpar->codec_id, AV_CODEC_ID_H264);
  EXPECT_EQ(st->codecpar->width, 320);
  EXPECT_EQ(st->codecpar->height, 240);
  EXPECT_EQ(st->codecpar->format, AV_PIX_FMT_YUV420P);
  const double duration = st->duration * av_q2d(st->time_base);
  EXPECT_NEAR(duration, 1.0, 1e-6);
  int frames = 0;
  AVPacket* pkt = av_packet_alloc();
  while (av_read_frame(fmt, pkt) >= 0) {
    frames += pkt->stream_index == si;
    av_packet_unref(pkt);
  }
  av_packet_free(&pkt);
  EXPECT_EQ(frames, 30);
  avformat_close_input(&fmt);
  std::filesystem::remove(path);
}

namespace {
// A frame of w x h with a pattern that differs in every row, column and channel: RGB top row
// first, and the same picture as RGBA bottom row first (alpha a value the sinks must ignore).
void test_frame(int w, int h, int f, std::vector<std::uint8_t>& rgb, std::vector<std::uint8_t>& rgba) {
  rgb.resize(static_cast<std::size_t>(w) * h * 3);
  rgba.resize(static_cast<std::size_t>(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const auto v = static_cast<std::uint8_t>((x * 3 + y * 5 + c * 70 + f * 11) % 256);
        rgb[(static_cast<std::size_t>(y) * w + x) * 3 + c] = v;
        rgba[(static_cast<std::size_t>(h - 1 - y) * w + x) * 4 + c] = v;
        rgba[(static_cast<std::size_t>(h - 1 - y) * w + x) * 4 + 3] = static_cast<std::uint8_t>(x * 7 + f);
      }
}
std::vector<char> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
// Keeps every frame it is given, as RGB top row first.
struct RecordingSink final : FrameSink {
  RecordingSink(int w, int h, std::vector<std::vector<std::uint8_t>>* out) : w(w), h(h), frames(out) {}
  void write(const std::vector<std::uint8_t>& rgb) override { frames->push_back(rgb); }
  void write_bottom_up(std::vector<std::uint8_t>& rgba) override {
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
    rgba_bottom_up_to_rgb(rgba.data(), w, h, rgb.data());
    frames->push_back(rgb);
    rgba.assign(rgba.size(), 0);  // a used buffer: the caller must not rely on its content
  }
  void finish() override {}
  int w, h;
  std::vector<std::vector<std::uint8_t>>* frames;
};
}  // namespace

namespace {
// Every frame's yuv420p planes (Y, then U, then V, rows packed) of an MP4, decoded.
std::vector<std::vector<std::uint8_t>> decoded_planes(const std::string& path) {
  std::vector<std::vector<std::uint8_t>> out;
  AVFormatContext* fmt = nullptr;
  if (avformat_open_input(&fmt, path.c_str(), nullptr, nullptr) != 0) return out;
  avformat_find_stream_info(fmt, nullptr);
  const int si = av_find_best_stream(fmt, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  const AVCodec* codec = avcodec_find_decoder(fmt->streams[si]->codecpar->codec_id);
  AVCodecContext* ctx = avcodec_alloc_context3(codec);
  avcodec_parameters_to_context(ctx, fmt->streams[si]->codecpar);
  avcodec_open2(ctx, codec, nullptr);
  AVPacket* pkt = av_packet_alloc();
  AVFrame* fr = av_frame_alloc();
  auto drain = [&] {
    while (avcodec_receive_frame(ctx, fr) == 0) {
      std::vector<std::uint8_t> planes;
      for (int c = 0; c < 3; ++c) {
        const int w = c ? (fr->width + 1) / 2 : fr->width, h = c ? (fr->height + 1) / 2 : fr->height;
        for (int y = 0; y < h; ++y)
          planes.insert(planes.end(), fr->data[c] + y * fr->linesize[c], fr->data[c] + y * fr->linesize[c] + w);
      }
      out.push_back(std::move(planes));
    }
  };
  while (av_read_frame(fmt, pkt) >= 0) {
    if (pkt->stream_index == si && avcodec_send_packet(ctx, pkt) == 0) drain();
    av_packet_unref(pkt);
  }
  avcodec_send_packet(ctx, nullptr);
  drain();
  av_frame_free(&fr);
  av_packet_free(&pkt);
  avcodec_free_context(&ctx);
  avformat_close_input(&fmt);
  return out;
}
}  // namespace

// A film's frames come as the GL reads them back (RGBA, bottom row first): the MP4 sink's colour
// conversion reads those rows upwards itself. Encoded losslessly (CRF 0), they decode to the
// yuv420p planes of the same frames given in RGB, top row first, within one level of rounding
// (libswscale's four-byte and three-byte paths may round differently; FFmpeg 5.1 here: no
// difference at all). A frame upside down, or with the alpha taken for a colour, differs by
// tens of levels. (The files are compared decoded: two lossy encodes of the same planes need
// not be the same bytes.)
TEST(Mp4Sink, BottomUpRgbaFramesEncodeAsTheirTopDownRgb) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string a = (dir / "icedem_test_topdown.mp4").string(), b = (dir / "icedem_test_bottomup.mp4").string();
  std::vector<std::uint8_t> rgb, rgba;
  {
    auto top = make_mp4_sink(a, 320, 240, 30.0, 0);
    auto bottom = make_mp4_sink(b, 320, 240, 30.0, 0);
    for (int f = 0; f < 12; ++f) {
      test_frame(320, 240, f, rgb, rgba);
      top->write(rgb);
      bottom->write_bottom_up(rgba);
    }
    top->finish();
    bottom->finish();
  }
  const auto pa = decoded_planes(a), pb = decoded_planes(b);
  ASSERT_EQ(pa.size(), 12u);
  ASSERT_EQ(pb.size(), 12u);
  int worst = 0;
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < pa.size(); ++f) {
    ASSERT_EQ(pa[f].size(), pb[f].size());
    for (std::size_t k = 0; k < pa[f].size(); ++k) {
      const int d = std::abs(int(pa[f][k]) - int(pb[f][k]));
      worst = std::max(worst, d);
      sum += d, ++n;
    }
  }
  std::printf("bottom-up against top-down frames: largest difference %d of 255, mean %.4f\n", worst, sum / n);
  EXPECT_LE(worst, 1);
  // The check can fail: the same frames, one of them flipped, differ by far more.
  std::vector<std::uint8_t> flipped(rgba.size());
  for (int y = 0; y < 240; ++y)
    std::copy_n(rgba.begin() + std::ptrdiff_t(y) * 320 * 4, 320 * 4,
                flipped.begin() + std::ptrdiff_t(239 - y) * 320 * 4);
  {
    auto wrong = make_mp4_sink(b, 320, 240, 30.0, 0);
    wrong->write_bottom_up(flipped);
    wrong->finish();
  }
  const auto pw = decoded_planes(b);
  ASSERT_EQ(pw.size(), 1u);
  int worst_flipped = 0;
  for (std::size_t k = 0; k < pw[0].size(); ++k)
    worst_flipped = std::max(worst_flipped, std::abs(int(pa.back()[k]) - int(pw[0][k])));
  EXPECT_GT(worst_flipped, 20);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// A still written from the readback's RGBA, bottom row first, is the PNG of its RGB picture.
TEST(PngSink, BottomUpRgbaStillIsTheSamePng) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string a = (dir / "icedem_test_topdown.png").string(), b = (dir / "icedem_test_bottomup.png").string();
  std::vector<std::uint8_t> rgb, rgba;
  test_frame(33, 17, 3, rgb, rgba);
  make_png_file_sink(a, 33, 17)->write(rgb);
  make_png_file_sink(b, 33, 17)->write_bottom_up(rgba);
  const auto fa = file_bytes(a), fb = file_bytes(b);
  EXPECT_GT(fa.size(), 100u);
  EXPECT_TRUE(fa == fb);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// The worker thread's queue: frames written top-down and bottom-up, mixed, reach the sink in
// order and unchanged; a bottom-up write hands the caller a buffer to fill (the written frames'
// buffers come back once the queue has turned over), and the caller's later writes into it
// change no queued frame.
TEST(AsyncSink, FramesKeepTheirOrderAndBuffersComeBack) {
  const int w = 16, h = 9;
  std::vector<std::vector<std::uint8_t>> got, want;
  std::size_t reused = 0;
  {
    AsyncSink sink(std::make_unique<RecordingSink>(w, h, &got), 2);
    std::vector<std::uint8_t> rgb, rgba, film;
    for (int f = 0; f < 40; ++f) {
      test_frame(w, h, f, rgb, rgba);
      want.push_back(rgb);
      if (f % 3 == 0) {
        sink.write(rgb);
      } else {
        film = rgba;  // the caller's buffer, filled as a readback would
        sink.write_bottom_up(film);
        reused += film.capacity() >= rgba.size();
        std::fill(film.begin(), film.end(), std::uint8_t{255});  // the next readback overwrites it
      }
    }
    sink.finish();
  }
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t k = 0; k < got.size(); ++k) EXPECT_TRUE(got[k] == want[k]) << "frame " << k;
  EXPECT_GT(reused, 13u) << "the written frames' buffers did not come back to the caller";
}

// A keyframed camera path passes through its keyframes: the target of each keyframe, and
// midway the interpolated target, appears at the centre of the frame.
TEST_F(RenderTest, KeyframedCameraPathPassesThroughKeys) {
  Patch p = make_patch();
  RenderSettings s;
  s.width = 320;
  s.height = 240;
  s.camera = CameraPreset::kPath;
  s.path = {{0.0, {-5.f, -6.f, 4.f}, {0.f, 0.f, 0.f}}, {2.0, {6.f, -6.f, 3.f}, {1.6f, 0.f, 0.f}}};
  Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r.upload(p.pos.data(), p.key.data(), p.bond.data());
  for (auto [t, target] : {std::pair{0.0, Vec3f{0.f, 0.f, 0.f}},
                           {1.0, Vec3f{0.8f, 0.f, 0.f}},
                           {2.0, Vec3f{1.6f, 0.f, 0.f}},
                           {5.0, Vec3f{1.6f, 0.f, 0.f}}}) {
    r.draw(t, 0.f, {0, 0, 0});
    const auto px = r.project(target);
    EXPECT_NEAR(px[0], 160.f, 0.5f) << "t = " << t;
    EXPECT_NEAR(px[1], 120.f, 0.5f) << "t = " << t;
  }
}

// Multisampling antialiases an intact sheet seen at a grazing angle (where the lattice of
// spheres shows moire): against a reference drawn at 4x the width and height without
// multisampling and box-filtered down (16 samples a pixel), the 4-sample frame's mean
// difference is under half the unantialiased frame's. Measured on llvmpipe (2026-12-17):
// 1 sample 3.33/255, 4 samples 1.03/255 (printed by the test). Spheres a few pixels wide
// alias in their shading as much as at their silhouettes: coverage alone (alpha to
// coverage, or a per-sample mask with shading once a pixel) gave 3.3-4.1/255 here.
TEST_F(RenderTest, MultisamplingApproachesTheSupersampledFrame) {
  std::vector<float> pos, key;
  const float d = 0.25f, row = d * std::sqrt(3.f) / 2.f;
  for (int j = 0; j < 40; ++j)
    for (int i = 0; i < 48; ++i) {
      pos.insert(pos.end(), {-6.f + i * d + (j % 2 ? 0.5f * d : 0.f), -4.3f + j * row, -0.125f, 0.5f * d});
      key.push_back(0.f);
    }
  SceneFrame scene;
  scene.lo = {-6.f, -4.3f, -0.25f};
  scene.hi = {6.f, 4.3f, 0.f};
  scene.focus = {6.f, 0.f, 0.f};
  scene.water_level = -0.5f;
  scene.seabed = -5.f;
  const MeshData no_legs;
  const int w = 320, h = 180;
  for (SphereDraw way : {SphereDraw::kRaster, SphereDraw::kCompute}) {
    auto frame = [&](int scale, int samples, int* used) {
      RenderSettings s;
      s.width = scale * w;
      s.height = scale * h;
      s.camera = CameraPreset::kOblique;
      s.samples = samples;
      s.overlay = false;
      s.spheres = way;
      Renderer r(s, scene, no_legs, key.size(), {});
      *used = r.samples();
      r.upload(pos.data(), key.data(), nullptr);
      r.draw(0.0, 0.f, {0, 0, 0});
      std::vector<std::uint8_t> rgb;
      r.read(rgb);
      return rgb;
    };
    int used = 0;
    const auto big = frame(4, 1, &used);
    std::vector<double> ref(static_cast<std::size_t>(w) * h * 3, 0.0);  // 4 x 4 box filter
    for (int y = 0; y < 4 * h; ++y)
      for (int x = 0; x < 4 * w; ++x)
        for (int c = 0; c < 3; ++c)
          ref[(static_cast<std::size_t>(y / 4) * w + x / 4) * 3 + c] +=
              big[(static_cast<std::size_t>(y) * 4 * w + x) * 3 + c] / 16.0;
    auto error = [&](const std::vector<std::uint8_t>& rgb) {
      double e = 0;
      for (std::size_t k = 0; k < rgb.size(); ++k) e += std::abs(rgb[k] - ref[k]);
      return e / rgb.size();
    };
    const double aliased = error(frame(1, 1, &used));
    const double msaa = error(frame(1, 4, &used));
    if (used < 4) GTEST_SKIP() << "this GL context offers " << used << " samples a pixel, not 4";
    std::printf("%s: mean difference from the 16-sample reference: 1 sample %.2f/255, %d samples %.2f/255\n",
                way == SphereDraw::kCompute ? "compute passes" : "impostors", aliased, used, msaa);
    EXPECT_GT(aliased, 2.0) << "the frame does not alias: the test shows nothing";
    EXPECT_LT(msaa, 0.5 * aliased);
  }
}

// The two ways of drawing the spheres (render.spheres: compute passes, impostors of the
// graphics pipeline) draw the same frame: the patch from the top (its bonds' lines, the leg,
// the water and the shadows) and in the quad layout, within the reference image's tolerance
// (mean difference under 3/255, under 1% of channels off by more than 40); and a frame
// with the particles' colours swapped is not within it (the comparison sees the spheres).
TEST_F(RenderTest, ComputeAndImpostorSpheresDrawTheSameFrame) {
  auto compare = [](const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    return image_difference(a.data(), b.data(), a.size());
  };
  Patch p = make_quad_patch();
  Renderer* r = nullptr;
  std::unique_ptr<Renderer> keep;
  const auto raster = render(p, CameraPreset::kTop, 4.f, &r, &keep, SphereDraw::kRaster);
  ASSERT_FALSE(r->compute_spheres());
  const auto compute = render(p, CameraPreset::kTop, 4.f, &r, &keep, SphereDraw::kCompute);
  ASSERT_TRUE(r->compute_spheres());
  const auto [mean, off] = compare(raster, compute);
  std::printf("top view: mean difference %.3f/255, %.4f of channels off by more than 40\n", mean, off);
  EXPECT_LT(mean, 3.0);
  EXPECT_LT(off, 0.01);
  for (auto& k : p.key) k = 1.f - k;  // the ramp reversed: the spheres' colours change
  const auto swapped = render(p, CameraPreset::kTop, 4.f, nullptr, nullptr, SphereDraw::kCompute);
  EXPECT_GT(compare(raster, swapped).second, 0.01) << "the comparison does not see the spheres";

  std::vector<std::vector<std::uint8_t>> quad;
  for (SphereDraw way : {SphereDraw::kRaster, SphereDraw::kCompute}) {
    RenderSettings s = quad_settings(640, 360);
    s.spheres = way;
    const Patch q = make_quad_patch();
    Renderer rq(s, q.scene, q.leg, q.pos.size() / 4, q.pairs);
    rq.upload(q.pos.data(), q.key.data(), q.bond.data());
    rq.draw(1.0, 4.f, {0, 0, 0});
    quad.emplace_back();
    rq.read(quad.back());
  }
  const auto [qmean, qoff] = compare(quad[0], quad[1]);
  std::printf("quad layout: mean difference %.3f/255, %.4f of channels off by more than 40\n", qmean, qoff);
  EXPECT_LT(qmean, 3.0);
  EXPECT_LT(qoff, 0.01);
}

// The overlay can be read on any frame: with a full chart (three legs, 12 s of loads, one
// leg's trace pinned at the chart's maximum) the legend's labels keep their white (every
// label pixel of the legend box is white or the box's dark panel: no trace runs over them),
// the chart and its legend do not overlap, and they sit where they hide the least of the
// sheet (top view: the sheet fills the middle).
TEST_F(RenderTest, OverlayLabelsStayLegibleWithAFullChart) {
  Patch p = make_patch();
  p.scene.legs = {"front", "rear left", "rear right"};
  RenderSettings s;
  s.width = 640;
  s.height = 360;
  s.camera = CameraPreset::kTop;
  Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r.upload(p.pos.data(), p.key.data(), p.bond.data());
  for (int k = 0; k <= 1200; ++k) {
    const double t = 0.01 * k;
    r.add_chart_sample(t, {2e6, 1e6 * (1 + std::sin(7 * t)), 1e6 * (k % 50 == 0 ? 2.0 : 0.3)});
  }
  r.draw(12.0, 0.f, {0, 0, 0});
  std::vector<std::uint8_t> rgb;
  r.read(rgb);
  const OverlayLayout& L = r.overlay_layout();
  ASSERT_GT(L.legend[2], L.legend[0]) << "no legend drawn";
  EXPECT_TRUE(L.legend[0] >= L.chart[2] || L.legend[2] <= L.chart[0]) << "the legend overlaps the chart";
  EXPECT_LT(L.hidden_ice, 0.05);
  // Inside the legend box every pixel is either text (white), the panel over the scene
  // (dark), a colour swatch or a bar: none is the bright mix of a trace over text. Count
  // white pixels (the labels) and check the label rows hold no coloured pixel.
  std::size_t white = 0, stained = 0;
  const int x0 = int(L.legend[0]) + 2, x1 = int(L.legend[2]) - 2;
  const float sc = L.scale;
  for (int l = 0; l < 3; ++l) {
    // The label's text band: from the legend's swatch column to the right edge, 7 px scaled.
    const int y0 = int(L.legend[1] + (8 + 11 * l) * sc), y1 = int(y0 + 5 * sc);
    for (int y = y0; y < y1; ++y)
      for (int x = x0 + int(12 * sc); x < x1; ++x) {
        const auto c = pixel(rgb, s.width, {float(x), float(y)});
        const int lo = std::min({c[0], c[1], c[2]}), hi = std::max({c[0], c[1], c[2]});
        if (lo > 240)
          ++white;
        else if (hi - lo > 40 && hi > 120)
          ++stained;  // saturated and bright: a trace's colour
      }
  }
  EXPECT_GT(white, 60u) << "the legs' names are not drawn in white";
  EXPECT_EQ(stained, 0u) << "coloured pixels over the legs' names";
  stbi_write_png("/tmp/overlay.png", s.width, s.height, 3, rgb.data(), s.width * 3);
}

// Depth cues: a particle held 1 m over the patch shades the patch where the sun's ray through
// it lands (darker by a fifth with depth cues on; not with them off), and a sphere 0.4 m
// under the water is drawn at least 15% nearer the water's colour than the same sphere above
// it (the tint's 1/e path is 1.5 m: 23% at 0.4 m seen from straight above). Both ways of
// drawing the spheres: with the compute passes the spheres' shadow is splatted by compute too.
TEST_F(RenderTest, ShadowsAndTheWaterDepthTint) {
  for (const SphereDraw way : {SphereDraw::kRaster, SphereDraw::kCompute}) {
    SCOPED_TRACE(way == SphereDraw::kCompute ? "compute passes" : "impostors");
    shadows_and_water_tint(way);
  }
}

void RenderTest::shadows_and_water_tint(SphereDraw way) {
  Patch p = make_patch();
  p.pos[4 * 24 + 0] = 0.0f, p.pos[4 * 24 + 1] = 0.0f, p.pos[4 * 24 + 2] = 0.9f;  // a loose one, over the patch
  const float len = std::sqrt(kSunDirection.x * kSunDirection.x + kSunDirection.y * kSunDirection.y +
                              kSunDirection.z * kSunDirection.z);
  const Vec3f sun{kSunDirection.x / len, kSunDirection.y / len, kSunDirection.z / len};
  const float top = -0.1f + 0.125f, drop = (0.9f - 0.125f - top) / sun.z;  // from its underside to the patch top
  const Vec3f shade{-drop * sun.x, -drop * sun.y, top};
  auto draw = [&](bool cues, std::vector<std::uint8_t>& rgb, std::unique_ptr<Renderer>& r) {
    RenderSettings s;
    s.width = 320;
    s.height = 240;
    s.camera = CameraPreset::kTop;
    s.depth_cues = cues;
    s.overlay = false;
    s.spheres = way;
    r = std::make_unique<Renderer>(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
    ASSERT_EQ(r->compute_spheres(), way == SphereDraw::kCompute);
    r->upload(p.pos.data(), p.key.data(), p.bond.data());
    r->draw(1.0, 0.f, {0, 0, 0});
    r->read(rgb);
  };
  std::vector<std::uint8_t> on, off;
  std::unique_ptr<Renderer> r_on, r_off;
  draw(true, on, r_on);
  draw(false, off, r_off);
  auto lum = [](std::array<int, 3> c) { return c[0] + c[1] + c[2]; };
  // The patch's particle under the shadow's centre, and one far from it: same shading off.
  const auto px = r_on->project(shade);
  const int shadow_on = lum(pixel(on, 320, px)), shadow_off = lum(pixel(off, 320, px));
  EXPECT_LT(shadow_on, 0.8 * shadow_off) << "no shadow under the raised particle";
  // Under the water: particle 0 moved 0.6 m down (the water level is -0.3 m).
  Patch q = p;
  std::vector<std::uint8_t> dry, wet;
  draw(true, dry, r_on);
  const auto at = r_on->project({q.pos[0], q.pos[1], q.pos[2]});
  const auto c_dry = pixel(dry, 320, at);
  p.pos[2] -= 0.6f;
  draw(true, wet, r_on);
  const auto c_wet = pixel(wet, 320, r_on->project({p.pos[0], p.pos[1], p.pos[2]}));
  auto to_water = [](std::array<int, 3> c) {  // the water colour (0.05, 0.22, 0.33) in 8 bits
    return std::hypot(c[0] - 12.75, c[1] - 56.1, c[2] - 84.15);
  };
  EXPECT_LT(to_water(c_wet), 0.85 * to_water(c_dry)) << "dry " << c_dry[0] << "," << c_dry[1] << "," << c_dry[2]
                                                     << " wet " << c_wet[0] << "," << c_wet[1] << "," << c_wet[2];
}

// The quad layout shows four views of the same scene: the leg's steel in each quadrant (top,
// oblique, side, the rear legs close up), and the chart placed where it hides the least ice.
TEST_F(RenderTest, QuadLayoutShowsTheLegInEveryView) {
  const Patch p = make_quad_patch();
  const RenderSettings s = quad_settings(640, 360);
  Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r.upload(p.pos.data(), p.key.data(), p.bond.data());
  for (int k = 0; k <= 100; ++k) r.add_chart_sample(0.1 * k, {1e6 * (1 + std::sin(0.5 * k))});
  r.draw(10.0, 0.f, {0, 0, 0});
  std::vector<std::uint8_t> rgb;
  r.read(rgb);
  ASSERT_EQ(r.views().size(), 4u);
  for (int q = 0; q < 4; ++q) {
    std::size_t yellow = 0;
    for (int y = (q / 2) * 180; y < (q / 2 + 1) * 180; ++y)
      for (int x = (q % 2) * 320; x < (q % 2 + 1) * 320; ++x) {
        const auto c = pixel(rgb, 640, {float(x), float(y)});
        yellow += c[0] > 120 && c[1] > 80 && c[2] < 70;
      }
    EXPECT_GT(yellow, 50u) << "quadrant " << q << " shows no leg";
  }
  EXPECT_LT(r.overlay_layout().hidden_ice, 0.05);
}

// Where the chart may go is judged by what each view shows of the sheet's box
// (Renderer::shows_sheet). Checked against the frame itself: a 40 x 40 m layer of
// overlapping spheres fills the box, and on a grid of pixels of each view of the quad layout (the rear legs'
// camera above the layer, with the box's far corners behind it) the pixels that show a
// sphere and those shows_sheet calls ice agree but for the layer's rim: at most 4% of a
// view's pixels differ.
TEST_F(RenderTest, ChartPlacementSeesTheSheetThatEachViewShows) {
  Patch p = make_quad_patch();
  p.pos.clear();
  p.key.clear();
  p.pairs.clear();
  p.bond.clear();
  for (int j = 0; j <= 80; ++j)
    for (int i = 0; i <= 80; ++i) {
      p.pos.insert(p.pos.end(), {-20.f + 0.5f * i, -20.f + 0.5f * j, -0.1f, 0.4f});  // overlapping: no gaps
      p.key.push_back(0.f);
    }
  p.scene.lo = {-20.4f, -20.4f, -0.5f};
  p.scene.hi = {20.4f, 20.4f, 0.3f};
  p.scene.water_level = -0.3f;
  RenderSettings s = quad_settings(640, 360);
  s.samples = 1;
  s.depth_cues = false;
  s.overlay = false;
  Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r.upload(p.pos.data(), p.key.data(), p.bond.data());
  r.draw(1.0, 0.f, {0, 0, 0});
  std::vector<std::uint8_t> rgb;
  r.read(rgb);
  ASSERT_EQ(r.views().size(), 4u);
  for (int q = 0; q < 4; ++q) {
    int differ = 0, seen = 0, n = 0;
    for (int y = (q / 2) * 180 + 2; y < (q / 2 + 1) * 180; y += 6)
      for (int x = (q % 2) * 320 + 2; x < (q % 2 + 1) * 320; x += 6) {
        const auto c = pixel(rgb, 640, {float(x), float(y)});
        // a sphere's grey (the sky is bluer, the water darker, the leg yellow)
        const int lo = std::min({c[0], c[1], c[2]}), hi = std::max({c[0], c[1], c[2]});
        const bool sphere = hi > 110 && hi - lo < 45;
        const bool said = r.shows_sheet(float(x), float(y), {0, 0, 0});
        differ += sphere != said;
        seen += sphere;
        ++n;
      }
    std::printf("view %d: %d of %d sampled pixels differ (%d show a sphere)\n", q, differ, n, seen);
    EXPECT_GT(seen, n / 10) << "view " << q << " shows little of the layer";
    EXPECT_LE(differ, n / 25) << "view " << q << ": " << differ << " of " << n << " pixels differ";
  }
}

// The chart keeps off where the ice will be, not only where it starts: with the sheet's box
// drifting 10 m along +x over the run (SceneFrame::reach_hi, from the scene's drive and
// duration), a top-view pixel 2.25 m downstream of the patch shows ice, and one 1.25 m
// upstream does not; without the drift neither does.
TEST_F(RenderTest, ChartPlacementCountsTheIcesDrift) {
  Patch p = make_quad_patch();
  const RenderSettings s = quad_settings(640, 360);
  const Vec3f downstream{3.f, 0.6f, -0.1f}, upstream{-2.f, 0.6f, -0.1f};
  {
    Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
    const auto d = r.project(downstream), u = r.project(upstream);
    ASSERT_TRUE(d[0] > 0 && d[0] < 320 && u[0] > 0 && u[0] < 320) << "not in the top view";
    EXPECT_FALSE(r.shows_sheet(d[0], d[1], {0, 0, 0}));
    EXPECT_FALSE(r.shows_sheet(u[0], u[1], {0, 0, 0}));
  }
  p.scene.reach_hi = {10.f, 0.f, 0.f};
  Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  const auto d = r.project(downstream), u = r.project(upstream);
  EXPECT_TRUE(r.shows_sheet(d[0], d[1], {0, 0, 0})) << "the drifted sheet is not seen downstream";
  EXPECT_FALSE(r.shows_sheet(u[0], u[1], {0, 0, 0}));
}

// A particle packed with a negative radius (its floe touches two legs or more) is drawn in
// the jamming highlight (turquoise), its neighbour with the same key in the ramp's colour.
TEST_F(RenderTest, JammedFloesAreHighlighted) {
  Patch p = make_patch();
  p.pos[4 * 0 + 3] = -p.pos[4 * 0 + 3];
  Renderer* r = nullptr;
  std::unique_ptr<Renderer> keep;
  const auto rgb = render(p, CameraPreset::kTop, 0.f, &r, &keep);
  const auto jam = pixel(rgb, 320, r->project({p.pos[0], p.pos[1], p.pos[2] + 0.1f}));
  const auto plain = pixel(rgb, 320, r->project({p.pos[4 * 6], p.pos[4 * 6 + 1], p.pos[4 * 6 + 2] + 0.1f}));
  EXPECT_GT(jam[1], jam[0] + 60) << jam[0] << "," << jam[1] << "," << jam[2];
  EXPECT_GT(jam[2], jam[0] + 40);
  EXPECT_LT(std::abs(plain[1] - plain[0]), 40) << "the unjammed particle is not the ramp's whitish blue";
}

// The passes' timing (bench --render's breakdown) observes and does not change: a frame timed
// with the queries has the pixels of the same frame untimed, byte for byte; its GPU parts are
// finite and non-negative and add up to its total, which lies within the host's wall time of
// the draw and the readback (the marks are executed between them); and once timing stops, the
// last timing stays as it was. Quad layout, 4 samples and depth cues: every pass runs.
TEST_F(RenderTest, PassTimingObservesTheFrameWithoutChangingIt) {
  const Patch p = make_quad_patch();
  RenderSettings s = quad_settings(480, 270);
  s.samples = 4;
  s.depth_cues = true;
  Renderer r(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r.upload(p.pos.data(), p.key.data(), p.bond.data());
  for (int k = 0; k <= 50; ++k) r.add_chart_sample(0.1 * k, {1e6 * (1 + std::sin(0.5 * k))});
  std::vector<std::uint8_t> plain, timed;
  r.draw(5.0, 0.f, {0, 0, 0});
  r.read(plain);
  r.set_timing(true);
  const auto t0 = std::chrono::steady_clock::now();
  r.draw(5.0, 0.f, {0, 0, 0});
  r.read(timed);
  const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(plain, timed) << "the timed frame's pixels differ";
  const FrameTiming t = r.timing();
  for (const double v : {t.shadow_ms, t.spheres_ms, t.bonds_ms, t.scene_ms, t.resolve_ms, t.overlay_ms, t.readback_ms,
                         t.gpu_total_ms, t.read_wait_ms, t.copy_ms}) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0);
  }
  EXPECT_GT(t.gpu_total_ms, 0.0) << "no GPU time measured for a whole frame";
  EXPECT_NEAR(t.shadow_ms + t.spheres_ms + t.bonds_ms + t.scene_ms + t.resolve_ms + t.overlay_ms + t.readback_ms,
              t.gpu_total_ms, 1e-6 * t.gpu_total_ms + 1e-9);
  EXPECT_LE(t.gpu_total_ms, wall_ms) << "GPU time beyond the frame's wall time";
  EXPECT_LE(t.read_wait_ms + t.copy_ms, wall_ms);
  r.set_timing(false);
  r.draw(5.0, 0.f, {0, 0, 0});
  r.read(timed);
  EXPECT_EQ(r.timing().gpu_total_ms, t.gpu_total_ms) << "an untimed frame changed the last timing";
}

// The readback's host copy: every pixel's R, G and B from the RGBA frame's mirrored row, alpha
// dropped, for widths that are and are not multiples of the four pixels it packs at a time.
TEST(Readback, RgbaBottomUpBecomesRgbTopDown) {
  for (const int w : {1, 3, 4, 5, 8, 13}) {
    for (const int h : {1, 2, 5}) {
      std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4), rgb(static_cast<std::size_t>(w) * h * 3);
      for (std::size_t k = 0; k < rgba.size(); ++k) rgba[k] = static_cast<std::uint8_t>((k * 37 + 11) % 251);
      rgba_bottom_up_to_rgb(rgba.data(), w, h, rgb.data());
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          for (int c = 0; c < 3; ++c)
            ASSERT_EQ(rgb[(static_cast<std::size_t>(y) * w + x) * 3 + c],
                      rgba[(static_cast<std::size_t>(h - 1 - y) * w + x) * 4 + c])
                << "w " << w << " h " << h << " pixel " << x << "," << y << " channel " << c;
    }
  }
}
