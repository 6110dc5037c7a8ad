#pragma once
// CUDA-GL interop for the renderer's particle and bond buffers: registered once, mapped once
// per frame so that a CUDA kernel writes the render data in place (no device-host copy).
// Built only with CUDA; GL must not touch the buffers while they are mapped.
#include <memory>

#include "sim/render_contract.h"

namespace icedem::render {

using MappedBuffers = render_contract::RenderBuffers;  // the layout of sim/render_contract.h

class CudaGlInterop {
 public:
  CudaGlInterop(unsigned pos_buffer, unsigned key_buffer, unsigned bond_buffer);
  ~CudaGlInterop();
  CudaGlInterop(const CudaGlInterop&) = delete;
  CudaGlInterop& operator=(const CudaGlInterop&) = delete;
  MappedBuffers map();
  void unmap();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

bool cuda_gl_interop_available();  // built with CUDA

}  // namespace icedem::render
