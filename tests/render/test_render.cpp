// Claims about the renderer on whatever EGL this machine has (llvmpipe here, label gl):
// a fixed state renders within tolerance of the reference image; intact and just-broken
// bonds have their colours; the camera presets frame the legs; MP4 files decode with the
// right frame count, duration, size and codec.
#include <gtest/gtest.h>
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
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
                                 std::unique_ptr<Renderer>* keep = nullptr) {
  RenderSettings s;
  s.width = 320;
  s.height = 240;
  s.camera = cam;
  auto r = std::make_unique<Renderer>(s, p.scene, p.leg, p.pos.size() / 4, p.pairs);
  r->upload(p.pos.data(), p.key.data(), p.bond.data());
  r->draw(1.0, frame, {0, 0, 0});
  std::vector<std::uint8_t> rgb;
  r->read(rgb);
  if (out) *out = r.get();
  if (keep) *keep = std::move(r);
  return rgb;
}

std::array<int, 3> pixel(const std::vector<std::uint8_t>& rgb, int w, std::array<float, 2> px) {
  const int x = static_cast<int>(px[0]), y = static_cast<int>(px[1]);
  const std::size_t o = (static_cast<std::size_t>(y) * w + x) * 3;
  return {rgb[o], rgb[o + 1], rgb[o + 2]};
}

}  // namespace

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ctx_ = context();
    if (!ctx_) GTEST_SKIP() << "no EGL context on this machine";
  }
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
  double sum = 0;
  std::size_t off = 0;
  for (std::size_t k = 0; k < rgb.size(); ++k) {
    const int d = std::abs(int(rgb[k]) - int(img[k]));
    sum += d;
    off += d > 40;
  }
  stbi_image_free(img);
  // Drivers differ in rasterisation details: mean error under 3/255, under 1% of channels off by > 40.
  EXPECT_LT(sum / rgb.size(), 3.0);
  EXPECT_LT(double(off) / rgb.size(), 0.01);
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
