#pragma once
// ICEDEM_HD marks functions compiled for both the host (g++) and the device (nvcc),
// as NanoVDB's __hostdev__: the one physics source shared by the cpu and cuda backends.
#if defined(__CUDACC__)
#define ICEDEM_HD __host__ __device__
#define ICEDEM_INLINE __forceinline__
#else
#define ICEDEM_HD
#define ICEDEM_INLINE inline
#endif
