#pragma once
// A move-only owner of one OpenGL object name (buffer, vertex array, texture, renderbuffer,
// framebuffer, program, shader, query): the object is deleted when its owner goes, also when a
// constructor throws half-way. Needs the GL context that made it to be current then. The
// header holds no GL types, so that including the renderer does not pull in GL.
#include <utility>

namespace icedem::render {

enum class GlKind { kBuffer, kVertexArray, kTexture, kRenderbuffer, kFramebuffer, kProgram, kShader, kQuery };

class GlObject {
 public:
  GlObject() = default;
  GlObject(GlKind kind, unsigned name) : kind_(kind), name_(name) {}
  GlObject(const GlObject&) = delete;
  GlObject& operator=(const GlObject&) = delete;
  GlObject(GlObject&& o) noexcept : kind_(o.kind_), name_(std::exchange(o.name_, 0)) {}
  GlObject& operator=(GlObject&& o) noexcept {
    if (this != &o) {
      reset();
      kind_ = o.kind_;
      name_ = std::exchange(o.name_, 0);
    }
    return *this;
  }
  ~GlObject() { reset(); }

  static GlObject make(GlKind kind);  // glGen*/glCreateProgram; a shader: GlObject(kShader, glCreateShader(type))

  unsigned get() const { return name_; }
  operator unsigned() const { return name_; }  // NOLINT: a GL name where the GL API takes one
  // Gives up ownership (the caller deletes the object).
  unsigned release() { return std::exchange(name_, 0); }

  void reset();  // deletes the object (none: nothing)

 private:
  GlKind kind_ = GlKind::kBuffer;
  unsigned name_ = 0;
};

}  // namespace icedem::render
