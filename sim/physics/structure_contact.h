#pragma once
// Contact geometry between an ice sphere and a rigid leg member: cylinders with flat ends
// (the paper's Fig. 5: side, base and edge modes) and cone frustums (upward-breaking cones).
#include "sim/physics/bond_law.h"
#include "sim/physics/params.h"
#include "sim/physics/vec.h"

namespace icedem::physics {

enum MemberKind : int { kMemberCylinder = 0, kMemberFrustum = 1 };

// A member from end centre A to end centre B (in its leg's frame); radius r0 at A, r1 at B.
struct Member {
  Vec3 a, b;
  double r0, r1;
  int kind;
  int leg;
};

enum ContactMode : int { kNoContact = 0, kSideContact = 1, kBaseContact = 2, kEdgeContact = 3 };

struct MemberHit {
  int mode;        // ContactMode
  double overlap;  // m, > 0 in contact
  Vec3 normal;     // unit, from the member surface towards the sphere centre
  Vec3 point;      // closest point on the member surface, m
};

// The paper's three-mode test (Fig. 5) for a cylinder of radius rc from A to B and a sphere of
// radius rb at P. AP, BP, AB, BA, QP (foot Q on the axis), BQ, BN and NP as in the text.
ICEDEM_HD ICEDEM_INLINE MemberHit cylinder_contact(Vec3 A, Vec3 B, double rc, Vec3 P, double rb) {
  MemberHit h{kNoContact, 0.0, {0, 0, 0}, {0, 0, 0}};
  const Vec3 AP = P - A, BP = P - B, AB = B - A, BA = A - B;
  const double lab = norm(AB);
  const Vec3 e = (1.0 / lab) * AB;
  const Vec3 QP = AP - dot(AP, e) * e;
  const double qp = norm(QP);
  if (dot(AP, BA) * dot(BP, BA) <= 0.0) {
    // (a) side: P between the end planes (area A1).
    if (qp < rc + rb && qp > 0.0) {
      h.mode = kSideContact;
      h.overlap = rc + rb - qp;
      h.normal = (1.0 / qp) * QP;
      h.point = P - (qp - rc) * h.normal;
    }
    return h;
  }
  // Beyond one end: E is that end's centre (the paper's B), outward axis direction ax.
  const bool beyond_a = dot(AP, BA) > 0.0;
  const Vec3 E = beyond_a ? A : B;
  const Vec3 ax = beyond_a ? -e : e;
  const Vec3 EP = P - E;
  const double bq = dot(EP, ax);  // |BQ|: distance from the end plane
  if (qp < rc) {
    // (b) base: area A2.
    if (bq < rb) {
      h.mode = kBaseContact;
      h.overlap = rb - bq;
      h.normal = ax;
      h.point = P - bq * ax;
    }
    return h;
  }
  // (c) edge: area A3; N on the rim nearest P, BN = rc QP/|QP|, NP = BP - BN.
  const Vec3 BN = (rc / qp) * QP;
  const Vec3 NP = EP - BN;
  const double np = norm(NP);
  if (np < rb && np > 0.0) {
    h.mode = kEdgeContact;
    h.overlap = rb - np;
    h.normal = (1.0 / np) * NP;
    h.point = E + BN;
  }
  return h;
}

// Closest point of segment (p0, p1) in the meridional (rho, t) plane to (q_r, q_t).
ICEDEM_HD ICEDEM_INLINE double seg_closest(double p0r, double p0t, double p1r, double p1t, double qr, double qt,
                                           double& cr, double& ct) {
  const double dr = p1r - p0r, dtt = p1t - p0t;
  const double l2 = dr * dr + dtt * dtt;
  double s = l2 > 0.0 ? ((qr - p0r) * dr + (qt - p0t) * dtt) / l2 : 0.0;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  cr = p0r + s * dr;
  ct = p0t + s * dtt;
  return (qr - cr) * (qr - cr) + (qt - ct) * (qt - ct);
}

// Frustum of a cone (solid, with flat ends) from A (radius r0) to B (radius r1): exact
// closest point in the meridional half-plane through P, where the solid is a trapezoid.
ICEDEM_HD ICEDEM_INLINE MemberHit frustum_contact(Vec3 A, Vec3 B, double r0, double r1, Vec3 P, double rb) {
  MemberHit h{kNoContact, 0.0, {0, 0, 0}, {0, 0, 0}};
  const Vec3 AB = B - A;
  const double L = norm(AB);
  const Vec3 e = (1.0 / L) * AB;
  const Vec3 AP = P - A;
  const double t = dot(AP, e);
  const Vec3 radial = AP - t * e;
  const double rho = norm(radial);
  // Cheap rejection: beyond the ends or the larger radius by more than the sphere radius.
  const double rmax = r0 > r1 ? r0 : r1;
  if (t < -rb || t > L + rb || rho > rmax + rb) return h;
  Vec3 er;
  if (rho > 1e-12) {
    er = (1.0 / rho) * radial;
  } else {  // on the axis: any radial direction
    const Vec3 ref = fabs(e.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    er = cross(e, ref);
    er = (1.0 / norm(er)) * er;
  }
  const double rt = r0 + (r1 - r0) * (t / L);  // surface radius at height t
  const bool inside = t >= 0.0 && t <= L && rho <= rt;
  // Candidate faces: side (r0,0)-(r1,L), base (0,0)-(r0,0), top (0,L)-(r1,L).
  double cr, ct, br, bt;
  double best = seg_closest(r0, 0.0, r1, L, rho, t, br, bt);
  int mode = kSideContact;
  double d2 = seg_closest(0.0, 0.0, r0, 0.0, rho, t, cr, ct);
  if (d2 < best) best = d2, br = cr, bt = ct, mode = kBaseContact;
  d2 = seg_closest(0.0, L, r1, L, rho, t, cr, ct);
  if (d2 < best) best = d2, br = cr, bt = ct, mode = kBaseContact;
  const double dist = sqrt(best);
  if (!inside && dist >= rb) return h;
  // Corners are rim edges.
  if ((br == r0 && bt == 0.0) || (br == r1 && bt == L)) mode = kEdgeContact;
  Vec3 n2;  // normal in (rho, t) coordinates
  double nr, nt;
  if (!inside && dist > 0.0) {
    nr = (rho - br) / dist;
    nt = (t - bt) / dist;
  } else if (mode == kSideContact) {  // outward normal of the side face
    const double sl = sqrt((r1 - r0) * (r1 - r0) + L * L);
    nr = L / sl;
    nt = -(r1 - r0) / sl;
  } else {
    nr = 0.0;
    nt = bt == 0.0 ? -1.0 : 1.0;
  }
  n2 = nr * er + nt * e;
  h.mode = mode;
  h.overlap = inside ? rb + dist : rb - dist;
  h.normal = n2;
  h.point = A + bt * e + br * er;
  return h;
}

ICEDEM_HD ICEDEM_INLINE MemberHit member_contact(const Member& m, Vec3 offset, Vec3 P, double rb) {
  const Vec3 A = m.a + offset, B = m.b + offset;
  if (m.kind == kMemberCylinder) return cylinder_contact(A, B, m.r0, P, rb);
  return frustum_contact(A, B, m.r0, m.r1, P, rb);
}

// The ice-steel contact law (paper Figs. 4-5): a spring-dashpot normal force clipped at zero
// (a wall does not pull) and viscously regularised Coulomb friction, at the contact point
// -radius * normal from the sphere's centre. `leg_velocity`: the member's velocity
// (compliant legs). Returns the force and torque on the particle.
//
// Crushing (docs/model.md, "Crushing"): the spring acts on the overlap beyond the particle's
// crushed depth `crush` (m), and the normal force stops at sp.crush_force; the excess overlap
// is returned in `crush` for the particle's crushed depth to grow by (steel does not crush,
// so the particle takes all of it).
struct SteelContact {
  Vec3 force, torque;
  float crush;  // m
};
ICEDEM_HD ICEDEM_INLINE SteelContact steel_contact(const StructureParams& sp, double radius, const MemberHit& h,
                                                   const Kin& a, Vec3 leg_velocity, float crush = 0.f) {
  const Vec3 nrm = h.normal;
  const Vec3 rc = (-radius) * nrm;
  double overlap = h.overlap - static_cast<double>(crush);
  if (overlap <= 0.0 || pulverised(crush, radius)) return {{0, 0, 0}, {0, 0, 0}, 0.f};
  const float excess = static_cast<float>(crush_excess(sp.kn, sp.crush_force, overlap));
  const Vec3 vrel = (a.v + cross(a.w, rc)) - leg_velocity;
  const double vn = dot(vrel, nrm);
  double fn = sp.kn * overlap - sp.damp_n * vn;
  fn = fn > 0.0 ? fn : 0.0;
  if (sp.crush_force > 0.0 && fn > sp.crush_force) fn = sp.crush_force;
  const Vec3 vt = vrel - vn * nrm;
  const double vtn = norm(vt);
  Vec3 f = fn * nrm;
  if (vtn > 0.0) {
    const double cap = sp.friction * fn, visc = sp.damp_t * vtn;
    f -= ((cap < visc ? cap : visc) / vtn) * vt;
  }
  return {f, cross(rc, f - fn * nrm), excess};
}

}  // namespace icedem::physics
