#include <cuda_gl_interop.h>

#include <cstdio>
#include <stdexcept>
#include <string>

#include "render/cuda_interop.h"

namespace icedem::render {

namespace {
void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess)
    throw std::runtime_error(std::string("CUDA-GL interop: ") + what + ": " + cudaGetErrorString(e));
}
}  // namespace

struct CudaGlInterop::Impl {
  cudaGraphicsResource_t res[3] = {nullptr, nullptr, nullptr};
  bool mapped = false;
};

CudaGlInterop::CudaGlInterop(unsigned pos, unsigned key, unsigned bond) : impl_(std::make_unique<Impl>()) {
  // Positions and keys are rewritten whole every frame; bond states are read (break frame) too.
  check(cudaGraphicsGLRegisterBuffer(&impl_->res[0], pos, cudaGraphicsRegisterFlagsWriteDiscard), "register positions");
  check(cudaGraphicsGLRegisterBuffer(&impl_->res[1], key, cudaGraphicsRegisterFlagsWriteDiscard), "register keys");
  check(cudaGraphicsGLRegisterBuffer(&impl_->res[2], bond, cudaGraphicsRegisterFlagsNone), "register bond states");
}

CudaGlInterop::~CudaGlInterop() {
  if (impl_->mapped) cudaGraphicsUnmapResources(3, impl_->res);
  for (auto r : impl_->res)
    if (r && cudaGraphicsUnregisterResource(r) != cudaSuccess) std::fprintf(stderr, "icedem: unregister failed\n");
}

MappedBuffers CudaGlInterop::map() {
  check(cudaGraphicsMapResources(3, impl_->res), "map");
  impl_->mapped = true;
  MappedBuffers m{};
  std::size_t bytes = 0;
  check(cudaGraphicsResourceGetMappedPointer(reinterpret_cast<void**>(&m.pos_radius), &bytes, impl_->res[0]),
        "pointer");
  check(cudaGraphicsResourceGetMappedPointer(reinterpret_cast<void**>(&m.key), &bytes, impl_->res[1]), "pointer");
  check(cudaGraphicsResourceGetMappedPointer(reinterpret_cast<void**>(&m.bond_state), &bytes, impl_->res[2]),
        "pointer");
  return m;
}

void CudaGlInterop::unmap() {
  check(cudaGraphicsUnmapResources(3, impl_->res), "unmap");
  impl_->mapped = false;
}

bool cuda_gl_interop_available() { return true; }

}  // namespace icedem::render
