#pragma once
// Set-ups shared by the backend suites: a suite parameterised by backend, a sheet of spheres,
// and settings without gravity.
#include <gtest/gtest.h>

#include <string>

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
