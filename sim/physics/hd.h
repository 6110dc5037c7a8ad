#pragma once
// ICEDEM_HD marks functions compiled for both the host (g++) and the device (nvcc),
// as NanoVDB's __hostdev__: the one physics source shared by the cpu and cuda backends.
#if defined(__CUDACC__)
#define ICEDEM_HD __host__ __device__
#define ICEDEM_INLINE __forceinline__
#else
#define ICEDEM_HD
// Forced on the host too: the force pass's loops then see the laws whole, and what depends
// only on the parameters is computed once a loop rather than once a bond.
#define ICEDEM_INLINE inline __attribute__((always_inline))
#endif
