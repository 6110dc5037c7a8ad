#pragma once
// Small fixed-size vector types usable in kernels (no STL, no allocation).
#include <cmath>

#include "sim/physics/hd.h"

namespace icedem::physics {

struct Vec3 {
  double x, y, z;
};

ICEDEM_HD ICEDEM_INLINE Vec3 make_vec3(double x, double y, double z) { return Vec3{x, y, z}; }
ICEDEM_HD ICEDEM_INLINE Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3 operator*(Vec3 a, double s) { return {s * a.x, s * a.y, s * a.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3& operator+=(Vec3& a, Vec3 b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}
ICEDEM_HD ICEDEM_INLINE Vec3& operator-=(Vec3& a, Vec3 b) {
  a.x -= b.x;
  a.y -= b.y;
  a.z -= b.z;
  return a;
}
ICEDEM_HD ICEDEM_INLINE double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
ICEDEM_HD ICEDEM_INLINE Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
ICEDEM_HD ICEDEM_INLINE double norm2(Vec3 a) { return dot(a, a); }
ICEDEM_HD ICEDEM_INLINE double norm(Vec3 a) { return sqrt(dot(a, a)); }

// Single-precision 3-vector for stored per-bond and per-contact state (forces, springs).
struct Vec3f {
  float x, y, z;
};
ICEDEM_HD ICEDEM_INLINE Vec3f to_f(Vec3 a) {
  return {static_cast<float>(a.x), static_cast<float>(a.y), static_cast<float>(a.z)};
}
ICEDEM_HD ICEDEM_INLINE Vec3 to_d(Vec3f a) { return {a.x, a.y, a.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3f operator+(Vec3f a, Vec3f b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3f operator-(Vec3f a, Vec3f b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3f operator-(Vec3f a) { return {-a.x, -a.y, -a.z}; }
ICEDEM_HD ICEDEM_INLINE Vec3f operator*(float s, Vec3f a) { return {s * a.x, s * a.y, s * a.z}; }
ICEDEM_HD ICEDEM_INLINE float dot(Vec3f a, Vec3f b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
ICEDEM_HD ICEDEM_INLINE Vec3f cross(Vec3f a, Vec3f b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
ICEDEM_HD ICEDEM_INLINE float norm(Vec3f a) { return sqrtf(dot(a, a)); }
// a where c holds, else b, component by component (no branch: loops over them vectorise).
ICEDEM_HD ICEDEM_INLINE Vec3f select(bool c, Vec3f a, Vec3f b) { return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z}; }

}  // namespace icedem::physics
