#pragma once
// ICEDEM_CUDA_CHECK(expr): throws std::runtime_error naming the expression, file, line and
// CUDA's message. Launches are followed by ICEDEM_CUDA_CHECK(cudaGetLastError()).
#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace icedem::cuda {

[[noreturn]] inline void throw_cuda_error(cudaError_t e, const char* expr, const char* file, int line) {
  std::string msg =
      std::string("CUDA error: ") + cudaGetErrorString(e) + " in " + expr + " at " + file + ":" + std::to_string(line);
  if (e == cudaErrorMemoryAllocation) msg += " (the GPU is out of memory: reduce the particle count)";
  throw std::runtime_error(msg);
}

}  // namespace icedem::cuda

#define ICEDEM_CUDA_CHECK(expr)                                                                               \
  do {                                                                                                        \
    cudaError_t icedem_err_ = (expr);                                                                         \
    if (icedem_err_ != cudaSuccess) ::icedem::cuda::throw_cuda_error(icedem_err_, #expr, __FILE__, __LINE__); \
  } while (0)
