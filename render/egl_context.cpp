#include "render/egl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <stdexcept>
#include <string>
#include <vector>

#ifndef EGL_CUDA_DEVICE_NV
#define EGL_CUDA_DEVICE_NV 0x323A
#endif

namespace icedem::render {

namespace {
std::string egl_error(const char* what) {
  char b[64];
  std::snprintf(b, sizeof b, " (EGL error 0x%04x)", eglGetError());
  return std::string(what) + b;
}
}  // namespace

EglContext::EglContext(const ContextRequest& r) {
  EGLDisplay dpy = EGL_NO_DISPLAY;
  if (r.cuda_device >= 0) {
    // The NVIDIA device that drives this CUDA device; no software fallback on a GPU run.
    if (!epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration") &&
        !epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_base"))
      throw std::runtime_error("EGL: device enumeration is not available; cannot pick the GPU for rendering");
    EGLint n = 0;
    eglQueryDevicesEXT(0, nullptr, &n);
    std::vector<EGLDeviceEXT> devs(n);
    eglQueryDevicesEXT(n, devs.data(), &n);
    for (EGLDeviceEXT d : devs) {
      EGLAttrib cuda = -1;
      if (eglQueryDeviceAttribEXT(d, EGL_CUDA_DEVICE_NV, &cuda) && cuda == r.cuda_device) {
        dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, d, nullptr);
        description_ = "EGL device of CUDA device " + std::to_string(r.cuda_device);
        break;
      }
    }
    if (dpy == EGL_NO_DISPLAY)
      throw std::runtime_error("EGL: no EGL device reports EGL_CUDA_DEVICE_NV = " + std::to_string(r.cuda_device) +
                               " (" + std::to_string(n) + " devices); is NVIDIA's EGL vendor library installed?");
  } else {
    dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    description_ = "Mesa surfaceless platform";
    if (dpy == EGL_NO_DISPLAY) throw std::runtime_error(egl_error("EGL: no surfaceless Mesa display"));
  }
  EGLint major = 0, minor = 0;
  if (!eglInitialize(dpy, &major, &minor)) throw std::runtime_error(egl_error("EGL: eglInitialize failed"));
  display_ = dpy;
  vendor_ = eglQueryString(dpy, EGL_VENDOR) ? eglQueryString(dpy, EGL_VENDOR) : "?";
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(egl_error("EGL: OpenGL API not available"));
  const EGLint cfg_attr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig cfg = nullptr;
  EGLint ncfg = 0;
  eglChooseConfig(dpy, cfg_attr, &cfg, 1, &ncfg);
  const EGLint ctx_attr[] = {
      EGL_CONTEXT_MAJOR_VERSION,           4,       EGL_CONTEXT_MINOR_VERSION, 5, EGL_CONTEXT_OPENGL_PROFILE_MASK,
      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext ctx = eglCreateContext(dpy, ncfg > 0 ? cfg : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ctx_attr);
  if (ctx == EGL_NO_CONTEXT) throw std::runtime_error(egl_error("EGL: cannot create an OpenGL 4.5 core context"));
  context_ = ctx;
  if (!eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx))
    throw std::runtime_error(egl_error("EGL: eglMakeCurrent without a surface failed"));
  const char* rend = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  renderer_ = rend ? rend : "?";
  if (r.cuda_device >= 0 && renderer_.find("llvmpipe") != std::string::npos)
    throw std::runtime_error("EGL: a GPU run got the software renderer (" + renderer_ + "); refusing");
  description_ += ", EGL " + std::to_string(major) + "." + std::to_string(minor) + ", vendor " + vendor_ +
                  ", renderer " + renderer_;
}

EglContext::~EglContext() {
  if (display_) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context_) eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
}

}  // namespace icedem::render
