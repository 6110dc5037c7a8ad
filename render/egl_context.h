#pragma once
// A headless OpenGL 4.5 core context through EGL, no display and no window: rendering goes
// to framebuffer objects. On NVIDIA the EGL device whose EGL_CUDA_DEVICE_NV equals the CUDA
// device in use; elsewhere Mesa's surfaceless platform (llvmpipe), named in the log.
#include <string>

namespace icedem::render {

struct ContextRequest {
  int cuda_device = -1;  // >= 0: must be the NVIDIA EGL device of this CUDA device (no fallback)
};

class EglContext {
 public:
  explicit EglContext(const ContextRequest& r);
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  const std::string& vendor() const { return vendor_; }      // EGL_VENDOR
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER
  const std::string& description() const { return description_; }

 private:
  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string vendor_, renderer_, description_;
};

}  // namespace icedem::render
