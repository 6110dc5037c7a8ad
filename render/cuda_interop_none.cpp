// Built without CUDA: there is no interop; callers check cuda_gl_interop_available().
#include <stdexcept>

#include "render/cuda_interop.h"

namespace icedem::render {
struct CudaGlInterop::Impl {};
CudaGlInterop::CudaGlInterop(unsigned, unsigned, unsigned) {
  throw std::runtime_error("CUDA-GL interop: icedem was built without CUDA");
}
CudaGlInterop::~CudaGlInterop() = default;
MappedBuffers CudaGlInterop::map() { return {}; }
void CudaGlInterop::unmap() {}
bool cuda_gl_interop_available() { return false; }
}  // namespace icedem::render
