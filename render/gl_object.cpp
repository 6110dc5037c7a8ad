#include "render/gl_object.h"

#include <epoxy/gl.h>

namespace icedem::render {

GlObject GlObject::make(GlKind kind) {
  GLuint n = 0;
  switch (kind) {
    case GlKind::kBuffer:
      glGenBuffers(1, &n);
      break;
    case GlKind::kVertexArray:
      glGenVertexArrays(1, &n);
      break;
    case GlKind::kTexture:
      glGenTextures(1, &n);
      break;
    case GlKind::kRenderbuffer:
      glGenRenderbuffers(1, &n);
      break;
    case GlKind::kFramebuffer:
      glGenFramebuffers(1, &n);
      break;
    case GlKind::kProgram:
      n = glCreateProgram();
      break;
    case GlKind::kShader:
      break;
    case GlKind::kQuery:
      glGenQueries(1, &n);
      break;
  }
  return {kind, n};
}

void GlObject::reset() {
  if (!name_) return;
  switch (kind_) {
    case GlKind::kBuffer:
      glDeleteBuffers(1, &name_);
      break;
    case GlKind::kVertexArray:
      glDeleteVertexArrays(1, &name_);
      break;
    case GlKind::kTexture:
      glDeleteTextures(1, &name_);
      break;
    case GlKind::kRenderbuffer:
      glDeleteRenderbuffers(1, &name_);
      break;
    case GlKind::kFramebuffer:
      glDeleteFramebuffers(1, &name_);
      break;
    case GlKind::kProgram:
      glDeleteProgram(name_);
      break;
    case GlKind::kShader:
      glDeleteShader(name_);
      break;
    case GlKind::kQuery:
      glDeleteQueries(1, &name_);
      break;
  }
  name_ = 0;
}

}  // namespace icedem::render
