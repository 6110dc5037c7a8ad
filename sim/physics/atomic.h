#pragma once
// Integer atomics usable in functors on both backends (counts, flags; never float sums).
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
