#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <vector>
#include <string>

#include "sim/backend/cpu/cpu_exec.h"
#include "sim/backend/stepper_core.h"

namespace icedem::cpu {

std::string Exec::device_name() const {
  std::string model = "CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return model + " (" + std::to_string(omp_get_max_threads()) + " OpenMP threads)";
}

double copy_bandwidth() {
  // 256 MiB copied in parallel chunks by the OpenMP threads, best of 5.
  const std::size_t bytes = std::size_t{256} << 20;
  std::vector<char> a(bytes, 1), b(bytes, 0);
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const int parts = omp_get_max_threads();
#pragma omp parallel for schedule(static)
    for (int k = 0; k < parts; ++k) {
      const std::size_t lo = bytes * k / parts, hi = bytes * (k + 1) / parts;
      std::memcpy(b.data() + lo, a.data() + lo, hi - lo);
    }
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return 2.0 * bytes / best;
}

std::unique_ptr<Stepper> make_stepper(const HostState& s, const physics::SimParams& p, const StepperOptions& o) {
  return std::make_unique<StepperCore<Exec>>(s, params_on(Backend::kCpu, p, s.size()), o);
}

}  // namespace icedem::cpu
