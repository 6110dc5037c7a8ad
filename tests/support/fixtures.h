#pragma once
// Set-ups shared by the backend suites: a suite parameterised by backend, a sheet of spheres,
// and settings without gravity.
#include <gtest/gtest.h>

#include <numeric>
#include <string>
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/material.h"
#include "sim/core/sheet_builder.h"

namespace icedem::test_support {

// Instantiated with "cpu" and "cuda"; the cuda instance skips where no device is present.
class BackendSuite : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    backend_ = parse_backend(GetParam());
    if (backend_ == Backend::kCuda && !cuda_available()) GTEST_SKIP() << cuda_unavailable_reason();
  }
  Backend backend_{};
};

// The bonded pieces of a state: per particle, a representative of its piece (union-find over
// the bonds), independent of how a builder labelled them.
inline std::vector<int> bonded_pieces(const HostState& s) {
  std::vector<int> parent(s.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const auto& b : s.bonds) parent[find(b.i)] = find(b.j);
  std::vector<int> root(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) root[i] = find(static_cast<int>(i));
  return root;
}

// An HCP sheet of spheres of `diameter`, `length` x `width` x `thickness` from `origin` (its
// low corner); its spec in `spec` when given.
inline HostState sheet(double length, double width, double thickness, physics::Vec3 origin = {0, 0, 0},
                       double diameter = 0.25, SheetSpec* spec = nullptr) {
  SheetSpec sp;
  sp.length = length;
  sp.width = width;
  sp.thickness = thickness;
  sp.diameter = diameter;
  sp.origin = origin;
  HostState s;
  build_sheet(sp, s);
  if (spec) *spec = sp;
  return s;
}

inline NumericsSettings no_gravity() {
  NumericsSettings n;
  n.gravity = {0, 0, 0};
  return n;
}

}  // namespace icedem::test_support
