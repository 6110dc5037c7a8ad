// Claim (slow, label `slow`): ice drifting at 0, 30 and 45 degrees onto a cylinder, the sheet
// generated facing the drift (the default orientation) and the far-field springs' anchors
// drifting with it, loads the cylinder along the drift:
// - turning the drift turns the load with it: over the same members, the ensemble-mean load
//   after the first metre of penetration (for 1.5 s) deviates from the drift at 30 and 45
//   degrees by the deviation at 0 degrees within 5 degrees;
// - at every angle the ensemble-mean direction agrees with the drift within two standard
//   errors of the members' directions.
// One run, or a handful, does not settle the direction to 5 degrees: the sheet often splits
// along the leg's axis and one half stays pressed against the leg's side while the other
// slides past, so a member's mean load points up to 40 degrees to one side, and which side
// follows the lattice's position across the leg. Measured (2026-12-18, CPU, 4 members, skin
// 0.3 D): deviations +32, +39, -11, -7 degrees at 0 degrees, ensemble means +7.9, +4.6, +9.8
// degrees at 0, 30, 45 (standard errors 12.9, 9.4, 10.6; the test passes, 6 min on 2 cores;
// on 2026-12-17, skin 0.1 D: +7.9, +8.0, +8.8); the drift's own 5 degrees would
// take about 100 members (docs/validation.md). Each angle runs kMembers members with the lattice moved as `icedem run
// --members` moves it, its position across stratified over the period of the rows (one member in each quarter) and
// along drawn from a fixed seed, the same members at every angle; each member's direction is printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

using namespace icedem;

namespace {

constexpr int kMembers = 4;

// The mean horizontal load on the cylinder after the first metre of penetration (N).
physics::Vec3 mean_load_after_first_metre(double deg, double offset_along, double offset_across) {
  const double a = deg * M_PI / 180.0;
  std::vector<std::string> sets{"sheet.length=8",
                                "sheet.width=8",
                                "sheet.y=0",
                                "drive.ramp=0.5",
                                "boundaries.edge_band=0.3",
                                "render.enabled=false",
                                "sheet.offset_along=" + std::to_string(offset_along),
                                "sheet.offset_across=" + std::to_string(offset_across)};
  // The leg's front face 5 cm ahead of the middle of the sheet's downstream edge, placed before
  // the drift is turned (the scene refuses a leg outside the ice's path).
  const scene::SceneDesc d0 = scene::load_scene(ICEDEM_SOURCE_DIR "/scenes/quickstart.toml", sets);
  const double reach = d0.sheet.spec.length + 0.05 + 0.5 * d0.structure.legs[0].cylinder.diameter;
  const physics::Vec3 along{std::cos(a), std::sin(a), 0}, across{-std::sin(a), std::cos(a), 0};
  const physics::Vec3 at = d0.sheet.spec.origin + reach * along + (0.5 * d0.sheet.spec.width) * across;
  sets.push_back("legs.0.x=" + std::to_string(at.x));
  sets.push_back("legs.0.y=" + std::to_string(at.y));
  sets.push_back("drive.direction_deg=" + std::to_string(deg));
  scene::SceneDesc d = scene::load_scene(ICEDEM_SOURCE_DIR "/scenes/quickstart.toml", sets);
  d.water.current = {std::cos(a), std::sin(a), 0.0};  // the current turned with the drift
  scene::Simulation sim = scene::build_simulation(d);
  auto st = make_stepper(Backend::kCpu, sim.state, sim.params, sim.options);
  const double dt = sim.params.step.dt;
  const double t_first_metre = 0.5 * d.drive.ramp + 1.0 / d.drive.speed;  // ramp's half plus 1 m
  st->step(static_cast<int>((t_first_metre + 1.5) / dt));
  physics::Vec3 f{0, 0, 0};
  int n = 0;
  for (const LoadSample& s : st->take_load_samples())
    if (s.time > t_first_metre) f.x += s.legs[0].force.x, f.y += s.legs[0].force.y, ++n;
  return n > 0 ? physics::Vec3{f.x / n, f.y / n, 0} : f;
}

double degrees_off(const physics::Vec3& f, double deg) {
  return std::remainder(std::atan2(f.y, f.x) - deg * M_PI / 180.0, 2 * M_PI) * 180.0 / M_PI;
}

}  // namespace

TEST(DriftDirectionSlow, CylinderLoadFollowsTheDrift) {
  const double D = scene::load_scene(ICEDEM_SOURCE_DIR "/scenes/quickstart.toml", {}).sheet.spec.diameter;
  double off_at_zero = 0;
  for (double deg : {0.0, 30.0, 45.0}) {
    SCOPED_TRACE(deg);
    std::mt19937_64 rng(1);  // the same members at every angle
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    physics::Vec3 sum{0, 0, 0};
    std::vector<double> member_off;
    for (int k = 0; k < kMembers; ++k) {
      // along in (-D, 0]; across in the k-th of kMembers equal parts of [-sqrt(3) D / 2, sqrt(3) D / 2).
      const double along = -unit(rng) * D, across = ((k + unit(rng)) / kMembers - 0.5) * std::sqrt(3.0) * D;
      const physics::Vec3 f = mean_load_after_first_metre(deg, along, across);
      ASSERT_GT(std::hypot(f.x, f.y), 0.0) << "member " << k << ": the cylinder was never loaded";
      std::printf("drift %4.0f deg, member %d (offset %+.3f, %+.3f m): mean load %.1f kN at %+.2f deg off\n", deg, k,
                  along, across, 1e-3 * std::hypot(f.x, f.y), degrees_off(f, deg));
      std::fflush(stdout);
      member_off.push_back(degrees_off(f, deg));
      sum.x += f.x, sum.y += f.y;
    }
    const double off = degrees_off(sum, deg);
    double mean = 0, var = 0;
    for (double o : member_off) mean += o / kMembers;
    for (double o : member_off) var += (o - mean) * (o - mean) / (kMembers - 1);
    const double stderr_deg = std::sqrt(var / kMembers);
    std::printf("drift %4.0f deg: ensemble-mean load %+.2f deg off (standard error %.1f deg)\n", deg, off, stderr_deg);
    std::fflush(stdout);
    EXPECT_LT(std::abs(off), 2 * stderr_deg)
        << "ensemble-mean load direction off the drift by " << off << " degrees, more than twice its standard error";
    if (deg == 0.0)
      off_at_zero = off;
    else
      EXPECT_LT(std::abs(off - off_at_zero), 5.0)
          << "turning the drift by " << deg << " degrees turned the mean load by " << deg + off - off_at_zero;
  }
}
