#pragma once
// The benchmark and comparison workload: a free two-layer sheet (D = 0.25 m, h = 0.5 m, as
// the paper's Table 3) of about `particles` spheres, torn by a shearing velocity field so
// that bonds soften and break and broken pieces touch.
#include "sim/core/host_state.h"
#include "sim/core/material.h"
#include "sim/core/sheet_builder.h"

namespace icedem {

struct BenchSheet {
  HostState state;
  physics::SimParams params;
  SheetSpec spec;
};

BenchSheet make_bench_sheet(long long particles, unsigned seed = 1);

}  // namespace icedem
