#pragma once
// Small fixed-size vector and quaternion types usable in kernels (no STL, no allocation).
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

// Unit quaternion (w, x, y, z) for particle orientation.
struct Quat {
  double w, x, y, z;
};

// q <- normalise(q + dt/2 (0, omega) q): first-order update for a world-frame angular
// velocity omega; no transcendental functions, so cpu and cuda agree to rounding.
ICEDEM_HD ICEDEM_INLINE Quat integrate_orientation(Quat q, Vec3 w, double dt) {
  const double h = 0.5 * dt;
  Quat r{q.w + h * (-w.x * q.x - w.y * q.y - w.z * q.z), q.x + h * (w.x * q.w + w.y * q.z - w.z * q.y),
         q.y + h * (w.y * q.w + w.z * q.x - w.x * q.z), q.z + h * (w.z * q.w + w.x * q.y - w.y * q.x)};
  const double inv = 1.0 / sqrt(r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z);
  return {r.w * inv, r.x * inv, r.y * inv, r.z * inv};
}

}  // namespace icedem::physics
