#pragma once
// Test fixture shared by the recorder tests: the tiny scene rendered at 320x240 from the top,
// its state with every bond broken and every other particle lifted by a diameter, so that
// bond lines show between the spheres.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

namespace icedem::test {

struct BrokenTiny {
  scene::SceneDesc scene;
  scene::Simulation sim;  // sim.state: the intact sheet
  HostState broken;
};

inline BrokenTiny make_broken_tiny() {
  BrokenTiny t;
  const char* env = std::getenv("ICEDEM_TEST_DATA");  // the test data where the tree was copied
  t.scene = scene::load_scene(std::string(env ? env : ICEDEM_TEST_DATA) + "/tiny.toml");
  t.scene.render.enabled = true;
  t.scene.render.width = 320;
  t.scene.render.height = 240;
  t.scene.render.camera = "top";
  t.sim = scene::build_simulation(t.scene);
  t.broken = t.sim.state;
  for (auto& b : t.broken.bond_state) b.status = physics::kBondBroken;
  for (std::size_t i = 0; i < t.broken.size(); i += 2) t.broken.x[i].z += 2.0 * t.sim.params.particle.radius;
  return t;
}

// Pixels of the just-broken bond colour (1, 0, 1).
inline std::size_t magenta_pixels(const std::vector<std::uint8_t>& rgb) {
  std::size_t n = 0;
  for (std::size_t k = 0; k + 2 < rgb.size(); k += 3) n += rgb[k] > 200 && rgb[k + 1] < 60 && rgb[k + 2] > 200;
  return n;
}

}  // namespace icedem::test
