// Claim (label gl): a recording that starts from a state whose bonds are already broken (a
// resumed run) does not show those bonds as just broken (magenta lines) in its first frame,
// while bonds that break after the recording starts are shown.
#include <gtest/gtest.h>

#include <cstdlib>

#include "app/video.h"
#include "render/egl_context.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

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

// Pixels of the just-broken colour (1, 0, 1).
std::size_t magenta(const std::vector<std::uint8_t>& rgb) {
  std::size_t n = 0;
  for (std::size_t k = 0; k + 2 < rgb.size(); k += 3) n += rgb[k] > 200 && rgb[k + 1] < 60 && rgb[k + 2] > 200;
  return n;
}

}  // namespace

TEST(VideoRecorder, BondsBrokenBeforeTheRecordingAreNotShownAsJustBroken) {
  if (!have_egl()) GTEST_SKIP() << "no EGL context on this machine";
  const char* env = std::getenv("ICEDEM_TEST_DATA");
  scene::SceneDesc d = scene::load_scene(std::string(env ? env : ICEDEM_TEST_DATA) + "/tiny.toml");
  d.render.enabled = true;
  d.render.width = 320;
  d.render.height = 240;
  d.render.camera = "top";
  scene::Simulation sim = scene::build_simulation(d);
  // Every bond broken and every other particle lifted by a diameter, so that bond lines
  // show between the spheres.
  HostState broken = sim.state;
  for (auto& b : broken.bond_state) b.status = physics::kBondBroken;
  for (std::size_t i = 0; i < broken.size(); i += 2) broken.x[i].z += 2.0 * sim.params.particle.radius;
  auto st = make_stepper(Backend::kCpu, broken, sim.params, sim.options);
  std::vector<std::uint8_t> rgb;
  {
    app::VideoRecorder resumed(d, broken, *st, "", false);
    resumed.render_only(*st, rgb);
    EXPECT_EQ(magenta(rgb), 0u) << "bonds broken before the recording flashed as just broken";
  }
  {
    // Control: a recording started from the intact sheet sees the same bonds break now.
    app::VideoRecorder fresh(d, sim.state, *st, "", false);
    fresh.render_only(*st, rgb);
    EXPECT_GT(magenta(rgb), 100u) << "the just-broken bonds were not drawn: the check above proves nothing";
  }
}
