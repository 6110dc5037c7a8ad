#include <omp.h>

#include <fstream>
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

std::unique_ptr<Stepper> make_stepper(const HostState& s, const physics::SimParams& p,
                                      const StepperOptions& o) {
  return std::make_unique<StepperCore<Exec>>(s, p, o);
}

}  // namespace icedem::cpu
