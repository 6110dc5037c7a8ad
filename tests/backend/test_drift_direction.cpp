// Claim (slow, label `slow`): ice drifting at 0, 30 and 45 degrees onto a cylinder, the sheet
// generated facing the drift (the default orientation) and the far-field springs' anchors
// drifting with it, loads the cylinder along the drift: the mean horizontal load after the
// first metre of penetration (for 1.5 s) points within 5 degrees of the drift direction.
// Measured on 2026-12-17 (CPU, one run each): 11.8, 7.0 and under 5 degrees off at 0, 30 and
// 45 degrees before the contacts' crushing limit; under 5, 5.03 and 10.4 with it (8c5a927):
// the claim fails. The 0-degree case has no turned sheet or moving anchor in play, so the
// spread there is that of a single run's asymmetric breaking in front of the leg; the claim
// is to be held by an ensemble's mean (docs/validation.md).
#include <gtest/gtest.h>

#include <cmath>

#include "sim/backend/stepper.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

using namespace icedem;

TEST(DriftDirectionSlow, CylinderLoadFollowsTheDrift) {
  for (double deg : {0.0, 30.0, 45.0}) {
    SCOPED_TRACE(deg);
    const double a = deg * M_PI / 180.0;
    scene::SceneDesc d =
        scene::load_scene(ICEDEM_SOURCE_DIR "/scenes/quickstart.toml",
                          {"sheet.length=8", "sheet.width=8", "sheet.y=0", "drive.ramp=0.5", "boundaries.edge_band=0.3",
                           "render.enabled=false", "drive.direction_deg=" + std::to_string(deg)});
    d.water.current = {std::cos(a), std::sin(a), 0.0};  // the current turned with the drift
    // The leg's front face 5 cm ahead of the middle of the sheet's downstream edge.
    const double reach = d.sheet.spec.length + 0.05 + 0.5 * d.structure.legs[0].cylinder.diameter;
    const physics::Vec3 along{std::cos(a), std::sin(a), 0}, across{-std::sin(a), std::cos(a), 0};
    const physics::Vec3 at = d.sheet.spec.origin + reach * along + (0.5 * d.sheet.spec.width) * across;
    d.structure.legs[0].x = at.x;
    d.structure.legs[0].y = at.y;
    d.structure.members = leg_members(d.structure.legs[0], 0);
    scene::Simulation sim = scene::build_simulation(d);
    auto st = make_stepper(Backend::kCpu, sim.state, sim.params, sim.options);
    const double dt = sim.params.step.dt, t_end = 0.5 * d.drive.ramp + 1.0 / d.drive.speed + 1.5;
    st->step(static_cast<int>(t_end / dt));
    double fx = 0, fy = 0;
    const double t_first_metre = 0.5 * d.drive.ramp + 1.0 / d.drive.speed;  // ramp's half plus 1 m
    for (const LoadSample& s : st->take_load_samples())
      if (s.time > t_first_metre) fx += s.legs[0].force.x, fy += s.legs[0].force.y;
    ASSERT_GT(std::hypot(fx, fy), 0.0) << "the cylinder was never loaded";
    const double off = std::remainder(std::atan2(fy, fx) - a, 2 * M_PI) * 180.0 / M_PI;
    EXPECT_LT(std::abs(off), 5.0) << "mean load direction off the drift by " << off << " degrees";
  }
}
