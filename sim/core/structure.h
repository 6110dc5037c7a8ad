#pragma once
// Rigid legs built from members (cylinders, cone frustums), the triangular open-truss
// generator, and the per-leg settings (fixed or compliant).
#include <string>
#include <vector>

#include "sim/physics/structure_contact.h"
#include "sim/core/host_state.h"
#include "sim/physics/vec.h"

namespace icedem {

// Triangular open-truss leg: three chords at the corners of an equilateral triangle of side
// `chord_spacing` (centreline to centreline), horizontal braces at every bay level, one
// diagonal brace per face and bay (alternating direction between bays).
struct TrussSpec {
  double chord_spacing = 12.0;  // m
  double chord_diameter = 0.9;  // m
  double brace_diameter = 0.4;  // m
  double bay_height = 4.0;      // m
  double z_bottom = -12.0;      // m
  double z_top = 8.0;           // m
};

struct CylinderSpec {
  double diameter = 4.0;
  double z_bottom = -12.0;
  double z_top = 8.0;
};

// Upward-breaking cone (diameter decreasing upwards) on a vertical column, as JZ20-2 MUQ.
struct ConeSpec {
  double waterline_diameter = 2.85;  // m, at z_waterline
  double slope_deg = 65.0;           // cone surface angle from the horizontal
  double top_diameter = 1.6;         // m, neck above the cone
  double bottom_diameter = 4.0;      // m, widest, at the cone's foot
  double z_waterline = 0.0;          // m
  double z_bottom = -8.0;            // bottom of the column below the cone
  double z_top = 8.0;                // top of the neck
};

struct CompliantSpec {
  bool enabled = false;
  double mass = 1.0e5;       // kg, modal mass
  double stiffness = 2.0e7;  // N/m
  double damping_ratio = 0.05;
  physics::Vec3 direction{1, 0, 0};  // the one degree of freedom
  double preload = 0.0;              // N, a constant force along direction (the virtual shear box's platen)
};

// A leg moved at a set velocity whatever the ice does (the virtual laboratory's loading
// roller and platen; sim/calibration).
struct PrescribedSpec {
  bool enabled = false;
  physics::Vec3 velocity{0, 0, 0};  // m/s
};

struct LegSpec {
  enum class Type { kCylinder, kCone, kTruss } type = Type::kCylinder;
  std::string name = "leg";
  double x = 0, y = 0;         // position of the leg axis, m
  double orientation_deg = 0;  // rotation about z (truss: first chord direction)
  CylinderSpec cylinder;
  ConeSpec cone;
  TrussSpec truss;
  CompliantSpec compliant;
  PrescribedSpec prescribed;
};

struct Structure {
  std::vector<LegSpec> legs;
  std::vector<physics::Member> members;  // in world coordinates, each tagged with its leg
  physics::Vec3 reference{0, 0, -30};    // moments are about this point (seabed below the rig)
  double friction = 0.1;                 // ice-steel Coulomb coefficient
  double search_margin = 0.5;            // m added to member bounding boxes (compliant motion)
};

// Members of one truss leg centred at (x, y), chords rotated by `orientation_deg`.
std::vector<physics::Member> truss_members(const TrussSpec& t, double x, double y, double orientation_deg, int leg);
std::vector<physics::Member> leg_members(const LegSpec& s, int leg);

// Adds a leg and its members; returns the leg index.
int add_leg(Structure& st, const LegSpec& s);

// The distance from a point to a member's surface as placed (to the nearest point of its
// axis, less the radius there: exact for a cylinder's side, a cone's within its slope's
// cosine), m; negative inside.
double distance_to_member(const physics::Member& m, physics::Vec3 p);

// The leg whose members come nearest to a point, and that distance (distance_to_member);
// leg -1 when there are none.
struct NearestLeg {
  int leg = -1;
  double distance = 0;
};
NearestLeg nearest_leg(const Structure& st, physics::Vec3 p);

// Throws std::invalid_argument when a leg starts inside the ice (a particle of `s` overlaps a
// member by more than 1e-3 radius): the first step would throw those particles out at the
// contact stiffness.
void check_legs_clear_of_ice(const Structure& st, const HostState& s, double radius);

}  // namespace icedem
