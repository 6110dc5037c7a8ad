#include "sim/scene/keel_settle.h"

#include <algorithm>
#include <cmath>

#include "sim/core/ridge.h"

namespace icedem::scene {

int settle_and_freeze_keel(Simulation& sim, const SceneDesc& d, Backend b,
                           const std::function<void(double, double)>& progress) {
  const RidgeSpec& r = d.ridge.spec;
  if (!r.enabled || !r.freeze_settled || !(r.freeze_bond_strength > 0) || sim.ridge.keel + sim.ridge.sail == 0)
    return 0;
  physics::SimParams p = sim.params;
  p.step.drive_velocity = {0, 0, 0};
  p.water.current = {0, 0, 0};
  HostState start = sim.state;
  for (auto& v : start.v) v = {0, 0, 0};
  auto st = make_stepper(b, start, p, StepperOptions{});
  const long long steps = std::max(1LL, std::llround(r.freeze_time / p.step.dt));
  for (long long n = 0; n < steps;) {
    const long long k = std::min(1000LL, steps - n);
    st->step(static_cast<int>(k));
    n += k;
    if (progress) progress(st->time(), static_cast<double>(steps) * p.step.dt);
  }
  st->download(sim.state);
  for (auto& v : sim.state.v) v = d.sheet.initial_velocity;
  for (auto& w : sim.state.w) w = {0, 0, 0};
  const int made =
      freeze_settled_bonds(sim.state, sim.ridge.body, d.sheet.spec.diameter, r.freeze_bond_strength, r.freeze_gap);
  sim.ridge.freeze_bonds += made;
  sim.ridge.settled_freeze_bonds = made;
  return made;
}

}  // namespace icedem::scene
