#include "sim/core/structure.h"

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace icedem {

using physics::Member;
using physics::Vec3;

namespace {
Member cyl(Vec3 a, Vec3 b, double d, int leg) { return Member{a, b, 0.5 * d, 0.5 * d, physics::kMemberCylinder, leg}; }
void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}
}  // namespace

std::vector<Member> truss_members(const TrussSpec& t, double x, double y, double orientation_deg, int leg) {
  require(t.chord_spacing > 0 && t.chord_diameter > 0 && t.brace_diameter > 0 && t.bay_height > 0,
          "truss: chord spacing, chord and brace diameters and bay height must be positive");
  require(t.z_top > t.z_bottom, "truss: z_top must lie above z_bottom");
  require(t.chord_diameter < t.chord_spacing, "truss: chords wider than their spacing");
  const int bays = std::max(1, static_cast<int>(std::round((t.z_top - t.z_bottom) / t.bay_height)));
  const double bay = (t.z_top - t.z_bottom) / bays;
  const double rc = t.chord_spacing / std::sqrt(3.0);  // circumradius of the chord triangle
  const double th0 = orientation_deg * M_PI / 180.0;
  Vec3 c[3];
  for (int k = 0; k < 3; ++k) {
    const double th = th0 + k * 2.0 * M_PI / 3.0;
    c[k] = {x + rc * std::cos(th), y + rc * std::sin(th), 0.0};
  }
  auto at = [&](int k, double z) { return Vec3{c[k].x, c[k].y, z}; };
  std::vector<Member> m;
  for (int k = 0; k < 3; ++k) m.push_back(cyl(at(k, t.z_bottom), at(k, t.z_top), t.chord_diameter, leg));
  for (int level = 0; level <= bays; ++level) {
    const double z = t.z_bottom + level * bay;
    for (int k = 0; k < 3; ++k) m.push_back(cyl(at(k, z), at((k + 1) % 3, z), t.brace_diameter, leg));
  }
  for (int b = 0; b < bays; ++b) {
    const double z0 = t.z_bottom + b * bay, z1 = z0 + bay;
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3;
      if (b % 2 == 0)
        m.push_back(cyl(at(k, z0), at(k1, z1), t.brace_diameter, leg));
      else
        m.push_back(cyl(at(k1, z0), at(k, z1), t.brace_diameter, leg));
    }
  }
  return m;
}

std::vector<Member> leg_members(const LegSpec& s, int leg) {
  switch (s.type) {
    case LegSpec::Type::kCylinder: {
      const auto& c = s.cylinder;
      require(c.diameter > 0 && c.z_top > c.z_bottom, "cylinder leg: diameter > 0 and z_top > z_bottom");
      return {cyl({s.x, s.y, c.z_bottom}, {s.x, s.y, c.z_top}, c.diameter, leg)};
    }
    case LegSpec::Type::kCone: {
      const auto& c = s.cone;
      require(c.slope_deg > 0 && c.slope_deg < 90, "cone leg: slope must lie in (0, 90) degrees");
      require(c.top_diameter > 0 && c.top_diameter < c.waterline_diameter && c.waterline_diameter < c.bottom_diameter,
              "cone leg: need top_diameter < waterline_diameter < bottom_diameter (upward-breaking cone)");
      const double tana = std::tan(c.slope_deg * M_PI / 180.0);
      const double z_cone_top = c.z_waterline + 0.5 * (c.waterline_diameter - c.top_diameter) * tana;
      const double z_cone_bot = c.z_waterline - 0.5 * (c.bottom_diameter - c.waterline_diameter) * tana;
      require(c.z_bottom < z_cone_bot && c.z_top > z_cone_top,
              "cone leg: the column must extend below the cone's foot and above its top");
      std::vector<Member> m;
      m.push_back(cyl({s.x, s.y, c.z_bottom}, {s.x, s.y, z_cone_bot}, c.bottom_diameter, leg));
      m.push_back(Member{{s.x, s.y, z_cone_bot},
                         {s.x, s.y, z_cone_top},
                         0.5 * c.bottom_diameter,
                         0.5 * c.top_diameter,
                         physics::kMemberFrustum,
                         leg});
      m.push_back(cyl({s.x, s.y, z_cone_top}, {s.x, s.y, c.z_top}, c.top_diameter, leg));
      return m;
    }
    case LegSpec::Type::kTruss:
      return truss_members(s.truss, s.x, s.y, s.orientation_deg, leg);
  }
  return {};
}

int add_leg(Structure& st, const LegSpec& s) {
  const int leg = static_cast<int>(st.legs.size());
  if (leg >= 8) throw std::invalid_argument("at most 8 legs are supported");
  if (s.compliant.enabled)
    require(s.compliant.mass > 0 && s.compliant.stiffness > 0 && s.compliant.damping_ratio >= 0,
            "compliant leg: mass and stiffness must be positive, damping ratio non-negative");
  auto m = leg_members(s, leg);
  st.members.insert(st.members.end(), m.begin(), m.end());
  st.legs.push_back(s);
  return leg;
}

// A leg must not start inside the ice: the first step would throw the particles it overlaps
// out at the contact stiffness. Each member is tested against the particles in its box.
void check_legs_clear_of_ice(const Structure& st, const HostState& s, double radius) {
  for (const auto& m : st.members) {
    const double r = std::max(m.r0, m.r1) + radius;
    const physics::Vec3 lo{std::min(m.a.x, m.b.x) - r, std::min(m.a.y, m.b.y) - r, std::min(m.a.z, m.b.z) - r};
    const physics::Vec3 hi{std::max(m.a.x, m.b.x) + r, std::max(m.a.y, m.b.y) + r, std::max(m.a.z, m.b.z) + r};
    for (const auto& p : s.x) {
      if (p.x < lo.x || p.x > hi.x || p.y < lo.y || p.y > hi.y || p.z < lo.z || p.z > hi.z) continue;
      const physics::MemberHit h = physics::member_contact(m, {0, 0, 0}, p, radius);
      if (h.mode != physics::kNoContact && h.overlap > 1e-3 * radius) {
        char where[160];
        std::snprintf(where, sizeof where, "a particle at (%.2f, %.2f, %.2f) m is %.3f m inside it", p.x, p.y, p.z,
                      h.overlap);
        throw std::invalid_argument("leg '" + st.legs[m.leg].name + "' starts inside the ice sheet: " + where +
                                    "; move the leg (legs.x, legs.y) or the sheet (sheet.x, sheet.y)");
      }
    }
  }
}

double distance_to_member(const physics::Member& m, physics::Vec3 p) {
  const physics::Vec3 ab = m.b - m.a;
  const double len2 = physics::dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(physics::dot(p - m.a, ab) / len2, 0.0, 1.0) : 0.0;
  return physics::norm(p - (m.a + t * ab)) - (m.r0 + t * (m.r1 - m.r0));
}

NearestLeg nearest_leg(const Structure& st, physics::Vec3 p) {
  NearestLeg n;
  for (const physics::Member& m : st.members) {
    const double d = distance_to_member(m, p);
    if (n.leg < 0 || d < n.distance) n = {m.leg, d};
  }
  return n;
}

}  // namespace icedem
