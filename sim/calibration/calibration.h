#pragma once
// Virtual laboratory tests on bonded specimens at a scene's resolution, and the calibration
// of bond strengths against target macro strengths (docs/calibration.md).
#include <vector>

#include "sim/backend/stepper.h"
#include "sim/core/material.h"

namespace icedem {

struct SpecimenResult {
  double strength = 0;    // Pa: flexural (three-point bending) or compressive (uniaxial)
  double modulus = 0;     // Pa: from the initial slope of the force-displacement curve
  double peak_force = 0;  // N
  int particles = 0;
  int layers = 0;
};

// Three-point bending of a beam of thickness h: span 8 h, three rows wide, simply supported
// on its bottom layer at both ends (vertical velocity held at zero, free to slide and turn),
// loaded at mid-span on its top layer at 0.05 m/s; sigma_f = 3 P L / (2 b h^2) at the peak
// load P, E = k L^3 / (48 I) from the initial stiffness k.
SpecimenResult three_point_bending(const IceMaterial& m, double diameter, double thickness, Backend b);

// In-plane uniaxial compression of a block 2 h long and h wide (the full thickness) between
// a fixed and a moving platen column at 0.02 m/s; sigma_c = P / (w h), E = k L / (w h).
SpecimenResult uniaxial_compression(const IceMaterial& m, double diameter, double thickness, Backend b);

struct CalibrationStep {
  double tensile_factor, shear_factor, compressive_factor;
  SpecimenResult flexural, compressive;
};

struct CalibrationResult {
  IceMaterial material;  // the targets with the calibrated tensile_factor and shear_factor
  std::vector<CalibrationStep> steps;
  bool converged = false;
};

// Scales tensile_factor until the macro flexural strength hits m.flexural_strength, and
// shear_factor and compressive_factor together until the macro compressive strength hits
// m.compressive_strength, both within `tolerance`, by steps factor <- factor target/measured.
CalibrationResult calibrate(const IceMaterial& m, double diameter, double thickness, Backend b, double tolerance = 0.05,
                            int max_iterations = 12);

}  // namespace icedem
