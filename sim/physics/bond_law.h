#pragma once
// Parallel-bond forces with linear-softening damage (paper eq. 1, Fig. 1).
#include "sim/physics/params.h"
#include "sim/physics/vec.h"

namespace icedem::physics {

enum BondStatus : unsigned char { kBondIntact = 0, kBondSoftening = 1, kBondBroken = 2 };

// History carried by a bond between steps.
struct BondState {
  Vec3f shear;      // accumulated tangential displacement of j relative to i, m
  Vec3f bend;       // accumulated bending rotation of j relative to i, rad
  float twist;      // accumulated twist rotation, rad
  float rn_max;     // peak normal-mode ratio delta/delta_crit reached so far
  float rs_max;     // peak shear-mode ratio reached so far
  unsigned char status;
};

// What the bond does to its two particles this step.
struct BondForce {
  Vec3f force_i;   // force on i, N (force on j is its negative)
  Vec3f torque_i;  // torque on i about its centre, N m
  Vec3f torque_j;  // torque on j about its centre, N m
};

// Kinematics of one particle.
struct Kin {
  Vec3 x, v, w;
};

// Secant stiffness factor after the ratio r = delta_max/delta_crit was reached:
// F = K1 delta for r <= 1; on the softening branch the envelope is
// F_env = F_max (delta_f - delta)/(delta_f - delta_crit) (eq. 1 with delta_f = soft_ratio
// delta_crit), and unloading/reloading follow the secant F = (F_env(delta_max)/delta_max) delta.
ICEDEM_HD ICEDEM_INLINE double softening_factor(double r_max, double soft_ratio) {
  if (r_max <= 1.0) return 1.0;
  if (r_max >= soft_ratio) return 0.0;
  return (soft_ratio - r_max) / ((soft_ratio - 1.0) * r_max);
}

// Normal force envelope of eq. (1) in units of F_max, for a monotonic opening r.
ICEDEM_HD ICEDEM_INLINE double softening_envelope(double r, double soft_ratio) {
  if (r <= 1.0) return r;
  if (r >= soft_ratio) return 0.0;
  return (soft_ratio - r) / (soft_ratio - 1.0);
}

// Advance bond history by one step and return the forces (units: N, N m).
// rest: rest length L0 (m); a, b: particles i and j with half-step velocities; dt: s.
// Normal displacement is total (|x_j - x_i| - L0, exact in double); shear, bending and twist
// are incremental and rotated into the current bond plane every step.
ICEDEM_HD ICEDEM_INLINE BondForce bond_update(const BondParams& p, double rest, BondState& s,
                                              const Kin& a, const Kin& b, double dt) {
  BondForce out{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}};
  if (s.status == kBondBroken) return out;
  const Vec3 d = b.x - a.x;
  const double len = norm(d);
  const Vec3 n = (1.0 / len) * d;
  const double dn = len - rest;
  const Vec3 c = a.x + 0.5 * d;  // contact point, midpoint of equal spheres
  const Vec3 ra = c - a.x, rb = c - b.x;
  const Vec3 vrel = (b.v + cross(b.w, rb)) - (a.v + cross(a.w, ra));
  const Vec3 vt = vrel - dot(vrel, n) * n;
  const Vec3 dth = dt * (b.w - a.w);
  const double dtwist = dot(dth, n);

  // Rotate stored vectors into the plane normal to the current n, keeping their length.
  Vec3 us = to_d(s.shear), tb = to_d(s.bend);
  const double us0 = norm(us), tb0 = norm(tb);
  us = us - dot(us, n) * n;
  tb = tb - dot(tb, n) * n;
  const double us1 = norm(us), tb1 = norm(tb);
  if (us1 > 0.0) us = (us0 / us1) * us;
  if (tb1 > 0.0) tb = (tb0 / tb1) * tb;
  us += dt * vt;
  tb += dth - dtwist * n;
  const double tw = s.twist + dtwist;

  // Mode ratios: peak fibre stress over strength (tension, compression, shear).
  const double tbn = norm(tb), usn = norm(us);
  const double rt = (dn + p.radius * tbn) * p.kn / p.sigma_t;
  const double rc = (-dn + p.radius * tbn) * p.kn / p.sigma_c;
  const double rs = (usn + p.radius * fabs(tw)) * p.ks / p.tau;
  double rn_max = s.rn_max, rs_max = s.rs_max;
  rn_max = fmax(rn_max, fmax(rt, rc));
  rs_max = fmax(rs_max, rs);
  s.shear = to_f(us);
  s.bend = to_f(tb);
  s.twist = static_cast<float>(tw);
  s.rn_max = static_cast<float>(rn_max);
  s.rs_max = static_cast<float>(rs_max);
  if (rn_max >= p.soft_ratio || rs_max >= p.soft_ratio) {
    s.status = kBondBroken;
    return out;
  }
  s.status = (rn_max > 1.0 || rs_max > 1.0) ? kBondSoftening : kBondIntact;
  const double fn_scale = softening_factor(rn_max, p.soft_ratio);
  const double fs_scale = softening_factor(rs_max, p.soft_ratio);

  const Vec3 f_n = (fn_scale * p.kn * p.area * dn) * n;  // tension pulls i towards j
  const Vec3 f_s = (fs_scale * p.ks * p.area) * us;
  const Vec3 m_b = (fn_scale * p.kn * p.inertia) * tb;
  const Vec3 m_t = (fs_scale * p.ks * p.polar * tw) * n;
  const Vec3 fi = f_n + f_s;
  out.force_i = to_f(fi);
  out.torque_i = to_f(cross(ra, f_s) + m_b + m_t);
  out.torque_j = to_f(cross(rb, -f_s) - m_b - m_t);
  return out;
}

// Elastic energy held by a bond (J): normal, shear, bending and twist springs.
ICEDEM_HD ICEDEM_INLINE double bond_energy(const BondParams& p, double rest, const BondState& s,
                                           Vec3 xi, Vec3 xj) {
  if (s.status == kBondBroken) return 0.0;
  const double dn = norm(xj - xi) - rest;
  const double fn = softening_factor(s.rn_max, p.soft_ratio);
  const double fs = softening_factor(s.rs_max, p.soft_ratio);
  const Vec3 us = to_d(s.shear), tb = to_d(s.bend);
  return 0.5 * fn * (p.kn * p.area * dn * dn + p.kn * p.inertia * norm2(tb)) +
         0.5 * fs * (p.ks * p.area * norm2(us) + p.ks * p.polar * s.twist * s.twist);
}

}  // namespace icedem::physics
