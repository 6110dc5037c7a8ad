#pragma once
// Integer atomics usable in functors on both backends (counts, flags, fixed-point sums; never
// float sums).
#include <cmath>

#include "sim/physics/hd.h"

namespace icedem::physics {

ICEDEM_HD ICEDEM_INLINE int atomic_add(int* p, int v) {
#if defined(__CUDA_ARCH__)
  return atomicAdd(p, v);
#else
  return __atomic_fetch_add(p, v, __ATOMIC_RELAXED);
#endif
}

ICEDEM_HD ICEDEM_INLINE int atomic_max(int* p, int v) {
#if defined(__CUDA_ARCH__)
  return atomicMax(p, v);
#else
  int cur = __atomic_load_n(p, __ATOMIC_RELAXED);
  while (cur < v && !__atomic_compare_exchange_n(p, &cur, v, true, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
  }
  return cur;
#endif
}

// The largest of two 64-bit keys (a value's order bits above an index: an argmax).
ICEDEM_HD ICEDEM_INLINE unsigned long long atomic_max(unsigned long long* p, unsigned long long v) {
#if defined(__CUDA_ARCH__)
  return atomicMax(p, v);
#else
  unsigned long long cur = __atomic_load_n(p, __ATOMIC_RELAXED);
  while (cur < v && !__atomic_compare_exchange_n(p, &cur, v, true, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
  }
  return cur;
#endif
}

ICEDEM_HD ICEDEM_INLINE int atomic_min(int* p, int v) {
#if defined(__CUDA_ARCH__)
  return atomicMin(p, v);
#else
  int cur = __atomic_load_n(p, __ATOMIC_RELAXED);
  while (cur > v && !__atomic_compare_exchange_n(p, &cur, v, true, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {
  }
  return cur;
#endif
}

ICEDEM_HD ICEDEM_INLINE int atomic_or(int* p, int v) {
#if defined(__CUDA_ARCH__)
  return atomicOr(p, v);
#else
  return __atomic_fetch_or(p, v, __ATOMIC_RELAXED);
#endif
}

// The bits of a non-negative float as an int: their order is the floats' order, so that
// atomic_max on them keeps the largest float.
ICEDEM_HD ICEDEM_INLINE int float_order_bits(float f) {
#if defined(__CUDA_ARCH__)
  return __float_as_int(f);
#else
  int b;
  __builtin_memcpy(&b, &f, sizeof b);
  return b;
#endif
}
ICEDEM_HD ICEDEM_INLINE float float_from_order_bits(int b) {
#if defined(__CUDA_ARCH__)
  return __int_as_float(b);
#else
  float f;
  __builtin_memcpy(&f, &b, sizeof f);
  return f;
#endif
}

// Fixed-point sums of forces and moments: kFixedScale units per N (or N m), resolution about
// 1e-6, range +-8.8e12. Integer addition is associative, so a sum is the same whatever order
// the threads add in: the leg loads are deterministic on both backends.
inline constexpr double kFixedScale = 1048576.0;  // 2^20

ICEDEM_HD ICEDEM_INLINE void atomic_add_fixed(long long* p, double v) {
  double s = v * kFixedScale;
  s = s < 4e18 ? (s > -4e18 ? s : -4e18) : 4e18;  // saturate (a NaN reads as the upper limit)
#if defined(__CUDA_ARCH__)
  atomicAdd(reinterpret_cast<unsigned long long*>(p), static_cast<unsigned long long>(__double2ll_rn(s)));
#else
  __atomic_fetch_add(p, std::llrint(s), __ATOMIC_RELAXED);
#endif
}

// Reads *p and leaves 0 there in one atomic step: a fixed-point sum taken by the thread that
// runs after every block of a pass (on the GPU through L2, never a block's stale L1 line).
ICEDEM_HD ICEDEM_INLINE long long atomic_take(long long* p) {
#if defined(__CUDA_ARCH__)
  return static_cast<long long>(atomicExch(reinterpret_cast<unsigned long long*>(p), 0ull));
#else
  return __atomic_exchange_n(p, 0LL, __ATOMIC_RELAXED);
#endif
}

// Sets *p to v if it still holds `expected`; returns the old value.
ICEDEM_HD ICEDEM_INLINE int atomic_cas(int* p, int expected, int v) {
#if defined(__CUDA_ARCH__)
  return atomicCAS(p, expected, v);
#else
  __atomic_compare_exchange_n(p, &expected, v, false, __ATOMIC_RELAXED, __ATOMIC_RELAXED);
  return expected;
#endif
}

}  // namespace icedem::physics
