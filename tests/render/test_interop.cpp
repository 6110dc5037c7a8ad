// Claims (label gpu): on the CUDA backend the frame rendered through CUDA-GL interop (a kernel
// writing into the registered GL buffers) equals the frame rendered by the upload path
// (pack on the device, copy to the host, glBufferSubData), within a tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "app/video.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"
#include "tests/render/broken_tiny.h"

using namespace icedem;

TEST(CudaGlInterop, InteropFrameEqualsUploadFrame) {
  if (!cuda_available()) GTEST_SKIP() << cuda_unavailable_reason();
  const char* env = std::getenv("ICEDEM_TEST_DATA");  // the test data where the tree was copied
  scene::SceneDesc d = scene::load_scene(std::string(env ? env : ICEDEM_TEST_DATA) + "/tiny.toml");
  d.render.enabled = true;
  d.render.width = 640;
  d.render.height = 360;
  scene::Simulation sim = scene::build_simulation(d);
  auto st = make_stepper(Backend::kCuda, sim.state, sim.params, sim.options);
  st->step(2000);
  std::vector<std::uint8_t> a, b;
  {
    app::VideoRecorder rec(d, sim.state, *st, "", true);
    ASSERT_TRUE(rec.uses_interop());
    std::printf("context: %s\n", rec.context_description().c_str());
    rec.render_only(*st, a);
  }
  {
    app::VideoRecorder rec(d, sim.state, *st, "", false);
    ASSERT_FALSE(rec.uses_interop());
    rec.render_only(*st, b);
  }
  ASSERT_EQ(a.size(), b.size());
  double sum = 0;
  std::size_t off = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const int e = std::abs(int(a[k]) - int(b[k]));
    sum += e;
    off += e > 8;
  }
  EXPECT_LT(sum / a.size(), 0.5);
  EXPECT_LT(double(off) / a.size(), 0.001);
}

// Claim (label gpu): a recording through interop that starts from a state with broken bonds
// (a resumed run) shows them as the upload path does: not as just broken (no magenta).
TEST(CudaGlInterop, ResumedRecordingDoesNotFlashEarlierBrokenBonds) {
  if (!cuda_available()) GTEST_SKIP() << cuda_unavailable_reason();
  const test::BrokenTiny t = test::make_broken_tiny();
  auto st = make_stepper(Backend::kCuda, t.broken, t.sim.params, t.sim.options);
  std::vector<std::uint8_t> a, b;
  {
    app::VideoRecorder rec(t.scene, t.broken, *st, "", true);
    ASSERT_TRUE(rec.uses_interop());
    rec.render_only(*st, a);
  }
  {
    app::VideoRecorder rec(t.scene, t.broken, *st, "", false);
    rec.render_only(*st, b);
  }
  EXPECT_EQ(test::magenta_pixels(a), 0u);
  ASSERT_EQ(a.size(), b.size());
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += std::abs(int(a[k]) - int(b[k]));
  EXPECT_LT(sum / a.size(), 0.5);
}
