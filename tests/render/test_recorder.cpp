// Claim (label gl): a recording that starts from a state whose bonds are already broken (a
// resumed run) does not show those bonds as just broken (magenta lines) in its first frame,
// while bonds that break after the recording starts are shown.
#include <gtest/gtest.h>

#include "app/video.h"
#include "render/egl_context.h"
#include "tests/render/broken_tiny.h"

using namespace icedem;

namespace {

bool have_egl() {
  try {
    render::EglContext ctx{render::ContextRequest{}};
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

TEST(VideoRecorder, BondsBrokenBeforeTheRecordingAreNotShownAsJustBroken) {
  if (!have_egl()) GTEST_SKIP() << "no EGL context on this machine";
  const test::BrokenTiny t = test::make_broken_tiny();
  auto st = make_stepper(Backend::kCpu, t.broken, t.sim.params, t.sim.options);
  std::vector<std::uint8_t> rgb;
  {
    app::VideoRecorder resumed(t.scene, t.broken, *st, "", false);
    resumed.render_only(*st, rgb);
    EXPECT_EQ(test::magenta_pixels(rgb), 0u) << "bonds broken before the recording flashed as just broken";
  }
  {
    // Control: a recording started from the intact sheet sees the same bonds break now.
    app::VideoRecorder fresh(t.scene, t.sim.state, *st, "", false);
    fresh.render_only(*st, rgb);
    EXPECT_GT(test::magenta_pixels(rgb), 100u)
        << "the just-broken bonds were not drawn: the check above proves nothing";
  }
}
