#pragma once
// Parallel-bond forces with linear-softening damage (paper eq. 1, Fig. 1).
#include "sim/physics/params.h"
#include "sim/physics/vec.h"

namespace icedem::physics {

enum BondStatus : unsigned char { kBondIntact = 0, kBondSoftening = 1, kBondBroken = 2 };

// History carried by a bond between steps.
struct BondState {
  Vec3f shear;  // accumulated tangential displacement of j relative to i, m
  Vec3f bend;   // accumulated bending rotation of j relative to i, rad
  float twist;  // accumulated twist rotation, rad
  float r_max;  // peak mode ratio delta/delta_crit reached so far, the larger of the normal
                // (tension, compression) and shear modes': the damage follows it alone
  unsigned char status;
};

// What the bond (or contact) does to its two particles this step.
struct BondForce {
  Vec3f force_i;   // force on i, N (force on j is its negative)
  Vec3f torque_i;  // torque on i about its centre, N m
  Vec3f torque_j;  // torque on j about its centre, N m
  float crush;     // m: each particle's crushed depth grows by at least this (crush_excess)
};

// Crushing (docs/model.md, "Crushing"). Each particle carries a crushed depth (the field
// `crush`): its contacts act on the overlap beyond the pair's crushed depths, as if it had
// lost that much of its radius. A particle's crushed depth stops at kMaxCrush of its radius:
// crushed through, it is pulverised ice: its bonds break, it touches neither steel nor ice,
// and its mass floats on with the water forces.
constexpr double kMaxCrush = 1.0;
// The smallest float not below t: for a float x, x >= t holds exactly when
// x >= float_at_least(t), so that a float is held to a double bound in single precision
// (and a loop over floats keeps masks of their width).
ICEDEM_HD ICEDEM_INLINE float float_at_least(double t) {
  const float f = static_cast<float>(t);
  return static_cast<double>(f) < t ? nextafterf(f, 3.0e38f) : f;
}
// A particle is pulverised once its crushed depth reaches kMaxCrush R (to a part in 1e6).
ICEDEM_HD ICEDEM_INLINE bool pulverised(float crush, double radius) {
  return static_cast<double>(crush) >= kMaxCrush * radius * (1.0 - 1e-6);
}
// The same bound as a float: pulverised(c, radius) == (c >= pulverised_depth(radius)).
ICEDEM_HD ICEDEM_INLINE float pulverised_depth(double radius) {
  return float_at_least(kMaxCrush * radius * (1.0 - 1e-6));
}
// Where the spring k (N/m) on `overlap` (m) would push harder than cap (N, > 0), the contact
// crushes: `overlap` is cut to cap / k and the excess is returned, half of it for each
// particle of a pair (the whole for a particle on steel). Below the cap, or when cap is 0
// (no limit), returns 0. Pulverised particles never reach a contact law (the force pass
// skips them), so every pair that does may crush further.
ICEDEM_HD ICEDEM_INLINE double crush_excess(double k, double cap, double& overlap) {
  if (!(cap > 0.0 && k * overlap > cap)) return 0.0;
  const double e = overlap - cap / k;
  overlap = cap / k;
  return e;
}

// Kinematics of one particle.
struct Kin {
  Vec3 x, v, w;
};

// Secant stiffness factor after the ratio r = delta_max/delta_crit was reached:
// F = K1 delta for r <= 1; on the softening branch the envelope is
// F_env = F_max (delta_f - delta)/(delta_f - delta_crit) (eq. 1 with delta_f = soft_ratio
// delta_crit), and unloading/reloading follow the secant F = (F_env(delta_max)/delta_max) delta.
// The bond law below is written without branches (every case computed, the one that applies
// selected), so that the CPU's loop over a block of bonds becomes vector code; the selected
// arithmetic is that of each case alone, so no result depends on it.
ICEDEM_HD ICEDEM_INLINE double softening_factor(double r_max, double soft_ratio) {
  const double secant = (soft_ratio - r_max) / ((soft_ratio - 1.0) * r_max);
  return r_max <= 1.0 ? 1.0 : (r_max >= soft_ratio ? 0.0 : secant);
}

// Normal force envelope of eq. (1) in units of F_max, for a monotonic opening r.
ICEDEM_HD ICEDEM_INLINE double softening_envelope(double r, double soft_ratio) {
  if (r <= 1.0) return r;
  if (r >= soft_ratio) return 0.0;
  return (soft_ratio - r) / (soft_ratio - 1.0);
}

// The bond's damage factor: one secant factor for all its springs, from the larger of the
// two mode ratios. Every force and moment of the bond then reaches zero together at the
// moment it breaks, so that breaking changes no force (docs/model.md, "Damage").
ICEDEM_HD ICEDEM_INLINE double bond_damage_factor(double r_max, double soft_ratio) {
  return softening_factor(r_max, soft_ratio);
}

// Normal force of the contact law on a pair at distance `len` closing at -vn with the
// dashpot c (N s/m): k_c overlap - c v_n, clipped at zero and at the crushing force, as a
// tension along n (<= 0: a push). The overlap is beyond the pair's crushed depths `crushed`;
// `crush` receives each particle's share of the crushing (crush_excess; 0 when the pair is
// apart). A compressed bond pushes at least this much (docs/model.md, "Bonds in compression").
ICEDEM_HD ICEDEM_INLINE float contact_floor(const BondParams& p, double len, float vn, float c, float crushed,
                                            float& crush) {
  const double overlap = p.contact_reach - static_cast<double>(crushed) - len;
  const double cap = p.crush_force, k = p.contact_kn;
  // crush_excess without its branch: beyond the cap the overlap is cut to cap / k (k > 0, so
  // a crushing pair touches).
  const bool crushing = (cap > 0.0) & (k * overlap > cap);
  const double acting = crushing ? cap / k : overlap;
  crush = crushing ? static_cast<float>(0.5 * (overlap - cap / k)) : 0.f;
  float push = static_cast<float>(k * acting) - c * vn;
  push = (cap > 0.0) & (push > static_cast<float>(cap)) ? static_cast<float>(cap) : push;
  return (overlap > 0.0) & (push > 0.f) ? -push : 0.f;
}

// True when a compressed bond of normal stiffness k_bond (N/m, damage included) is softer
// than the contact law, which then carries the compression.
ICEDEM_HD ICEDEM_INLINE bool compression_by_contact(const BondParams& p, double k_bond) {
  return k_bond < p.contact_kn * (1.0 - 1e-6);
}

ICEDEM_HD ICEDEM_INLINE float larger(float a, float b) { return a > b ? a : b; }

// One step of a bond that holds at its start (status intact or softening): the forces it
// applies (units: N, N m) and its new history `next`, status included.
// rest: rest length L0 (m); a, b: particles i and j with half-step velocities; dt: s;
// crushed: the sum of the two particles' crushed depths (m), for the contact law's floor;
// strength: the bond's strengths over the ice's, in (0, 1] (a freeze bond between rubble
// blocks holds its share of sigma_t, sigma_c and tau; its springs are the ice's).
// Normal displacement is total, |x_j - x_i| - L0 in double (it is a small difference of
// lengths); shear, bending and twist are incremental and rotated into the current bond plane
// every step. The differences of positions and velocities are taken in double; the rest of
// the bond's arithmetic (directions, increments, forces) is single precision, which is also
// the precision of the stored history and of the returned forces.
// Each spring has a dashpot in parallel (p.damp_*), scaled by the same damage factor.
// Written without branches (each case computed, the one that applies selected, masks of the
// width of the data), so that the CPU's loop over a block of bonds becomes vector code
// (kernels::ParticleStep::block); the selected arithmetic is that of the case alone.
ICEDEM_HD ICEDEM_INLINE BondForce bond_law_holding(const BondParams& p, double rest, const BondState& s,
                                                   BondState& next, const Kin& a, const Kin& b, double dt,
                                                   float crushed, float strength = 1.f) {
  const Vec3 dd = b.x - a.x;
  const double len = norm(dd);
  const float dn = static_cast<float>(len - rest);
  const Vec3f d = to_f(dd);
  const Vec3f n = static_cast<float>(1.0 / len) * d;
  // Contact point at the midpoint of equal spheres: r_i = d/2, r_j = -d/2, so the relative
  // velocity at it is (v_j - v_i) - (w_i + w_j) x d/2.
  const Vec3f ra = 0.5f * d;
  const Vec3f vrel = to_f(b.v - a.v) - cross(to_f(a.w + b.w), ra);
  const float vn = dot(vrel, n);
  const Vec3f vt = vrel - vn * n;
  const float h = static_cast<float>(dt);
  const Vec3f wrel = to_f(b.w - a.w);
  const float wtw = dot(wrel, n);
  const Vec3f wbend = wrel - wtw * n;
  const Vec3f dth = h * wrel;
  const float dtwist = h * wtw;

  // Rotate stored vectors into the plane normal to the current n, keeping their length.
  Vec3f us = s.shear, tb = s.bend;
  const float us0 = norm(us), tb0 = norm(tb);
  us = us - dot(us, n) * n;
  tb = tb - dot(tb, n) * n;
  const float us1 = norm(us), tb1 = norm(tb);
  us = select(us1 > 0.f, (us0 / us1) * us, us);
  tb = select(tb1 > 0.f, (tb0 / tb1) * tb, tb);
  us = us + h * vt;
  tb = tb + (dth - dtwist * n);
  const float tw = s.twist + dtwist;

  // Mode ratios: peak fibre stress over strength (tension, compression, shear).
  const float R = static_cast<float>(p.radius), kn = static_cast<float>(p.kn), ks = static_cast<float>(p.ks);
  const float tbn = norm(tb), usn = norm(us);
  const float rt = (dn + R * tbn) * kn / (strength * static_cast<float>(p.sigma_t));
  const float rc = (-dn + R * tbn) * kn / (strength * static_cast<float>(p.sigma_c));
  const float rs = (usn + R * fabsf(tw)) * ks / (strength * static_cast<float>(p.tau));
  // The larger of the modes' peaks: the damage, the break and the status depend on it alone.
  const float r_max = larger(s.r_max, larger(larger(rt, rc), rs));
  // At delta_f the pair goes on as a contact from the next step; this step it already pushes
  // as one (the contact floor alone, no shear, no moments).
  const float breaking = float_at_least(p.soft_ratio);
  const bool breaks = r_max >= breaking;
  const float D = static_cast<float>(bond_damage_factor(r_max, p.soft_ratio));

  // Normal: tension pulls i towards j. In compression the pair follows the stiffer of the
  // damaged bond's spring and the contact's (comparing stiffnesses, not forces, makes the
  // switch happen once, as the damage grows); the compressive dashpot passes from the bond's
  // to the contact's with the damage, so that neither the switch nor the break steps the force.
  const float k_bond = D * kn * static_cast<float>(p.area);
  const float c_bond = D * static_cast<float>(p.damp_n);
  const bool by_contact = breaks | ((dn < 0.f) & compression_by_contact(p, k_bond));
  const float c_floor =
      breaks ? static_cast<float>(p.contact_damp_n) : c_bond + (1.f - D) * static_cast<float>(p.contact_damp_n);
  float crush = 0.f;
  const float floor = contact_floor(p, len, vn, c_floor, crushed, crush);
  const float fn = by_contact ? floor : k_bond * dn + c_bond * vn;
  const Vec3f f_n = fn * n;
  const Vec3f f_s = D * ((ks * static_cast<float>(p.area)) * us + static_cast<float>(p.damp_s) * vt);
  const Vec3f m_b = D * ((kn * static_cast<float>(p.inertia)) * tb + static_cast<float>(p.damp_b) * wbend);
  const Vec3f m_t = (D * (ks * static_cast<float>(p.polar) * tw + static_cast<float>(p.damp_t) * wtw)) * n;
  const Vec3f r_fs = cross(ra, f_s);  // r_j = -r_i, so r_j x (-f_s) = r_i x f_s
  const Vec3f zero{0.f, 0.f, 0.f};
  BondForce out;
  out.force_i = select(breaks, f_n, f_n + f_s);
  out.torque_i = select(breaks, zero, r_fs + m_b + m_t);
  out.torque_j = select(breaks, zero, r_fs - m_b - m_t);
  out.crush = by_contact ? crush : 0.f;
  next.shear = us;
  next.bend = tb;
  next.twist = tw;
  next.r_max = r_max;
  next.status = breaks ? kBondBroken : (r_max > 1.f ? kBondSoftening : kBondIntact);
  return out;
}

// Advance bond history by one step and return the forces: bond_law_holding for a bond that
// holds; a bond already broken gets no force and keeps its state.
ICEDEM_HD ICEDEM_INLINE BondForce bond_update(const BondParams& p, double rest, BondState& s, const Kin& a,
                                              const Kin& b, double dt, float crushed = 0.f, float strength = 1.f) {
  if (s.status == kBondBroken) return BondForce{{0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, {0.f, 0.f, 0.f}, 0.f};
  BondState next;
  const BondForce out = bond_law_holding(p, rest, s, next, a, b, dt, crushed, strength);
  s = next;
  return out;
}

// Elastic energy held by a bond (J): normal, shear, bending and twist springs.
ICEDEM_HD ICEDEM_INLINE double bond_energy(const BondParams& p, double rest, const BondState& s, Vec3 xi, Vec3 xj) {
  if (s.status == kBondBroken) return 0.0;
  const double len = norm(xj - xi), dn = len - rest;
  const double D = bond_damage_factor(s.r_max, p.soft_ratio);
  const double overlap = fmax(0.0, p.contact_reach - len);
  // In compression the normal spring is the stiffer of the damaged bond and the contact.
  const double normal = dn < 0 && compression_by_contact(p, D * p.kn * p.area) ? p.contact_kn * overlap * overlap
                                                                               : D * p.kn * p.area * dn * dn;
  const Vec3 us = to_d(s.shear), tb = to_d(s.bend);
  return 0.5 *
         (normal + D * (p.kn * p.inertia * norm2(tb) + p.ks * p.area * norm2(us) + p.ks * p.polar * s.twist * s.twist));
}

}  // namespace icedem::physics
