#pragma once
// Sea water acting on an ice particle: buoyancy, Morison current drag, heave and roll
// damping. See docs/model.md, "Water".
#include "sim/physics/vec.h"

namespace icedem::physics {

enum BuoyancyModel : int {
  kBuoyancySphere = 0,  // spherical cap of each sphere below the still-water level
  kBuoyancyPlate = 1,   // each particle floats the vertical slab of plate ice it stands for
};

struct WaterParams {
  int enabled;
  int model;              // BuoyancyModel
  double level;           // still-water level z, m
  double density;         // rho_w, kg/m^3
  double drag_cd;         // Morison drag coefficient C_D
  Vec3 current;           // current velocity, m/s (horizontal)
  double heave_damping;   // 1/s, on the vertical velocity of the submerged fraction
  double roll_damping;    // 1/s, on the angular velocity of the submerged fraction
  double column_area;     // plate model: plan area one particle stands for, m^2
  double drag_per_depth;  // plate model: drag area per metre of submerged slab, m (A_c rho_w/(rho_i h))
  double g;               // gravity magnitude, m/s^2
};

// Volume of a sphere of radius r immersed to depth `depth` (0..2r): pi z^2 (3r - z) / 3.
ICEDEM_HD ICEDEM_INLINE double sphere_cap_volume(double r, double depth) {
  const double z = depth < 0.0 ? 0.0 : (depth > 2.0 * r ? 2.0 * r : depth);
  return M_PI * z * z * (3.0 * r - z) / 3.0;
}

struct WaterForce {
  Vec3 force, torque;
  double submerged;  // submerged fraction 0..1
};

// slab_lo, slab_hi: extent of the particle's plate slab below and above its centre (plate
// model); r: sphere radius; mass, inertia of the particle.
ICEDEM_HD ICEDEM_INLINE WaterForce water_force(const WaterParams& w, double r, double mass, double inertia, Vec3 x,
                                               Vec3 v, Vec3 om, float slab_lo, float slab_hi) {
  WaterForce out{{0, 0, 0}, {0, 0, 0}, 0.0};
  if (!w.enabled) return out;
  double vol, frac, area;
  if (w.model == kBuoyancyPlate) {
    const double h = static_cast<double>(slab_lo) + slab_hi;
    double sub = w.level - (x.z - slab_lo);
    sub = sub < 0.0 ? 0.0 : (sub > h ? h : sub);
    vol = w.column_area * sub;
    frac = sub / h;
    area = w.drag_per_depth * sub;  // a floating column's particles share its plan area
  } else {
    vol = sphere_cap_volume(r, w.level - (x.z - r));
    frac = vol / (4.0 / 3.0 * M_PI * r * r * r);
    area = M_PI * r * r * frac;
  }
  out.submerged = frac;
  if (frac <= 0.0) return out;
  // Archimedes: rho_w g V_submerged, upwards.
  out.force.z += w.density * w.g * vol;
  // Morison drag 1/2 rho_w C_D A |u_r| u_r, u_r = current - v (horizontal).
  const Vec3 ur{w.current.x - v.x, w.current.y - v.y, 0.0};
  const double s = norm(ur);
  out.force += (0.5 * w.density * w.drag_cd * area * s) * ur;
  // Heave and roll damping (radiation damping of a floating body, linearised).
  out.force.z -= w.heave_damping * frac * mass * v.z;
  out.torque = (-w.roll_damping * frac * inertia) * om;
  return out;
}

}  // namespace icedem::physics
