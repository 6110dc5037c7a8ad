#pragma once
// DeviceBuffer<T>: move-only owner of device memory; every transfer is an explicit call.
#include <cstdio>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sim/backend/cuda/cuda_check.h"

namespace icedem::cuda {

template <class T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept : p_(std::exchange(o.p_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
      release();
      p_ = std::exchange(o.p_, nullptr);
      n_ = std::exchange(o.n_, 0);
    }
    return *this;
  }
  ~DeviceBuffer() { release(); }

  // A new size drops the contents (HostBuffer::resize does the same); the same size keeps them.
  void resize(std::size_t n) {
    if (n == n_) return;
    release();
    if (n) ICEDEM_CUDA_CHECK(cudaMalloc(&p_, n * sizeof(T)));
    n_ = n;
  }
  void upload(const std::vector<T>& src) { upload(src.data(), src.size()); }
  void upload(const T* src, std::size_t n) {
    resize(n);
    if (n) ICEDEM_CUDA_CHECK(cudaMemcpy(p_, src, n * sizeof(T), cudaMemcpyHostToDevice));
  }
  // Copies into the first src.size() elements, keeping the allocation.
  void upload_into(const std::vector<T>& src) {
    if (src.size() > n_) throw std::logic_error("upload_into: source larger than the buffer");
    if (!src.empty()) ICEDEM_CUDA_CHECK(cudaMemcpy(p_, src.data(), src.size() * sizeof(T), cudaMemcpyHostToDevice));
  }
  void download(std::vector<T>& dst) const {
    dst.resize(n_);
    if (n_) ICEDEM_CUDA_CHECK(cudaMemcpy(dst.data(), p_, n_ * sizeof(T), cudaMemcpyDeviceToHost));
  }
  // One element, after the work queued before it (a wait for the device).
  T read(std::size_t i) const {
    if (i >= n_) throw std::out_of_range("DeviceBuffer::read past the end");
    T v;
    ICEDEM_CUDA_CHECK(cudaMemcpy(&v, p_ + i, sizeof(T), cudaMemcpyDeviceToHost));
    return v;
  }
  void zero() { fill_bytes(0); }
  void fill_bytes(unsigned char b) {
    if (n_) ICEDEM_CUDA_CHECK(cudaMemsetAsync(p_, b, n_ * sizeof(T)));
  }
  T* data() { return p_; }
  const T* data() const { return p_; }
  std::size_t size() const { return n_; }
  std::size_t bytes() const { return n_ * sizeof(T); }

 private:
  void release() {
    if (p_) {
      cudaError_t e = cudaFree(p_);
      if (e != cudaSuccess) std::fprintf(stderr, "icedem: cudaFree failed: %s\n", cudaGetErrorString(e));
    }
    p_ = nullptr;
    n_ = 0;
  }
  T* p_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace icedem::cuda
