#pragma once
// The periodic actions of a run (load records, snapshots, checkpoints, frames, jam counts) are
// scheduled at whole steps: occurrence k of a series of interval I is due at step_at(k I), the
// first step at or after k I. The stepping is split wherever something is due, so that the
// chunks (checkpoints, frames, signals) never change what is written.
#include <climits>
#include <cmath>

namespace icedem::app {

class StepClock {
 public:
  explicit StepClock(double dt) : dt_(dt) {}
  long long step_at(double t) const { return static_cast<long long>(std::ceil(t / dt_ - 1e-9)); }
  // The first index k >= 0 of a series k * interval whose step is at least `from`.
  long long first_due(double interval, long long from) const {
    long long k =
        std::max<long long>(0, static_cast<long long>(std::floor(static_cast<double>(from) * dt_ / interval)) - 1);
    while (step_at(static_cast<double>(k) * interval) < from) ++k;
    return k;
  }
  double dt() const { return dt_; }

 private:
  double dt_;
};

// One periodic series: its interval (s; 0: off) and the index of its next occurrence.
struct Periodic {
  double interval = 0;
  long long next = 0;
  bool on() const { return interval > 0; }
  // The step the next occurrence falls on (LLONG_MAX when off).
  long long due(const StepClock& c) const { return on() ? c.step_at(static_cast<double>(next) * interval) : LLONG_MAX; }
  bool is_due(const StepClock& c, long long done) const { return on() && done >= due(c); }
};

}  // namespace icedem::app
