#include <stdexcept>

#include "sim/backend/stepper.h"

namespace icedem {

Backend parse_backend(const std::string& name) {
  if (name == "auto") return Backend::kAuto;
  if (name == "cpu") return Backend::kCpu;
  if (name == "cuda") return Backend::kCuda;
  throw std::invalid_argument("unknown backend '" + name + "' (expected auto, cpu or cuda)");
}

std::string backend_name(Backend b) {
  switch (b) {
    case Backend::kAuto:
      return "auto";
    case Backend::kCpu:
      return "cpu";
    case Backend::kCuda:
      return "cuda";
  }
  return "?";
}

#ifdef ICEDEM_HAVE_CUDA
bool cuda_available() { return cuda::device_count() > 0; }
bool cuda_memory(std::size_t& f, std::size_t& t) { return cuda_available() && cuda::memory_info(f, t); }
std::string cuda_unavailable_reason() {
  return cuda_available() ? "" : "no CUDA device is visible (cudaGetDeviceCount returned 0 or failed)";
}
#else
bool cuda_available() { return false; }
bool cuda_memory(std::size_t& f, std::size_t& t) {
  f = t = 0;
  return false;
}
std::string cuda_unavailable_reason() { return "icedem was built without CUDA (no nvcc found at configure time)"; }
#endif

physics::BondShares bond_shares_on(Backend b, physics::BondShares s, std::size_t particles) {
  if (s != physics::kSharesAuto) return s;
  if (b == Backend::kCpu) return physics::kSharesGathered;
  return particles >= kRecomputedSharesFromParticles ? physics::kSharesRecomputed : physics::kSharesGathered;
}

int particle_lanes_on(Backend b, int lanes, std::size_t particles) {
  if (!physics::particle_lanes_valid(lanes))
    throw std::invalid_argument("particle_lanes must be 0 (auto) or a power of two up to " +
                                std::to_string(physics::kMaxParticleLanes) + " (is " + std::to_string(lanes) + ")");
  if (b == Backend::kCpu) return 1;
  if (lanes > 0) return lanes;
  int w = 1;
  while (w < kAutoParticleLanesMax && particles * static_cast<std::size_t>(2 * w) <= kAutoParticleLaneThreads) w *= 2;
  return w;
}

physics::SimParams params_on(Backend b, physics::SimParams p, std::size_t particles) {
  p.bond_shares = bond_shares_on(b, p.bond_shares, particles);
  p.particle_lanes = particle_lanes_on(b, p.particle_lanes, particles);
  return p;
}

double copy_bandwidth(Backend b) {
  if (b == Backend::kAuto) b = cuda_available() ? Backend::kCuda : Backend::kCpu;
  if (b == Backend::kCpu) return cpu::copy_bandwidth();
#ifdef ICEDEM_HAVE_CUDA
  if (!cuda_available()) throw std::runtime_error("backend cuda: " + cuda_unavailable_reason());
  return cuda::copy_bandwidth();
#else
  throw std::runtime_error("backend cuda: " + cuda_unavailable_reason());
#endif
}

std::unique_ptr<Stepper> make_stepper(Backend b, const HostState& s, const physics::SimParams& p,
                                      const StepperOptions& o) {
  if (b == Backend::kAuto) b = cuda_available() ? Backend::kCuda : Backend::kCpu;
  if (b == Backend::kCpu) return cpu::make_stepper(s, p, o);
#ifdef ICEDEM_HAVE_CUDA
  if (!cuda_available())
    throw std::runtime_error("backend cuda: " + cuda_unavailable_reason() +
                             "; run with --backend cpu (or auto, which "
                             "takes the GPU when there is one)");
  return cuda::make_stepper(s, p, o);
#else
  throw std::runtime_error("backend cuda: " + cuda_unavailable_reason() +
                           "; run with --backend cpu (or auto, which "
                           "takes the GPU when there is one)");
#endif
}

}  // namespace icedem
