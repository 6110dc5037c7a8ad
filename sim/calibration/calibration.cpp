#include "sim/calibration/calibration.h"

#include <chrono>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <unordered_map>

#include "sim/core/sheet_builder.h"
#include "sim/core/structure.h"

namespace icedem {

namespace {

NumericsSettings lab_numerics() {
  NumericsSettings n;
  n.gravity = {0, 0, 0};
  n.grid_margin = 1.0;
  n.grid_margin_z = 1.0;
  n.damp_lin = 5.0;  // damps the specimen's vibrations; the loading itself is quasi-static
  n.damp_rot = 5.0;
  n.drive_ramp = 0.0;
  return n;
}

constexpr double kGap = 1e-7;               // m between a roller or platen and the specimen at the start
constexpr int kChunk = 10;                  // steps between readings
constexpr double kConsolidationTime = 8.0;  // s, the longest the shear box's platen presses before shearing
// The farthest a platen or servo wall may move while the rubble consolidates, as a share of
// the box's height (rubble of porosity 0.4 packed to 0.1 shrinks by a third): the fixtures'
// contact search reaches that far (lab_stepper), and a leg moved further stops the test.
constexpr double kConsolidationReach = 0.35;

// The least-squares line y = intercept + slope x through (x, y) points; NaN for fewer than two
// points or a single x.
struct Line {
  double intercept, slope;
};
Line least_squares_line(const std::vector<std::array<double, 2>>& xy) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& [x, y] : xy) sx += x, sy += y, sxx += x * x, sxy += x * y;
  const double n = static_cast<double>(xy.size()), det = n * sxx - sx * sx;
  if (xy.size() < 2 || !(det > 0)) return {std::nan(""), std::nan("")};
  const double slope = (n * sxy - sx * sy) / det;
  return {(sy - slope * sx) / n, slope};
}

// A rigid, frictionless lab fixture: one cylinder member (radius r from a to b) as a leg of
// its own, fixed or moved at `velocity`.
void add_fixture(Structure& st, physics::Vec3 a, physics::Vec3 b, double r, physics::Vec3 velocity) {
  LegSpec leg;
  leg.name = "fixture" + std::to_string(st.legs.size());
  leg.prescribed.enabled = physics::norm(velocity) > 0;
  leg.prescribed.velocity = velocity;
  const int id = static_cast<int>(st.legs.size());
  st.legs.push_back(leg);
  st.members.push_back(physics::Member{a, b, r, r, physics::kMemberCylinder, id});
}

// One reading of the specimen: the load on the driven fixture (N), the specimen's own
// deformation (m) and, for compression, its lateral strain.
struct Reading {
  double travel, force, deformation, lateral;
};

struct Curve {
  double peak = 0, stiffness = 0, lateral_slope = 0;
};

// Loads until the force (each step's, averaged over ten) first falls to 80% of its peak, or
// the fixture has travelled
// `max_travel`; the stiffness is the least-squares slope of force against the specimen's
// deformation, and the lateral slope that of lateral strain against deformation, while the
// force is below half the peak, before the peak. The first `settle` of travel (the fixture
// closing on the specimen, a transient) counts for neither.
template <class Read>
Curve load(Stepper& st, HostState& s, double speed, double max_travel, double settle, Read read) {
  const double dt = st.params().step.dt;
  const long long max_steps = static_cast<long long>(max_travel / (speed * dt)) + 1;
  std::vector<Reading> r;
  Curve c;
  std::size_t at_peak = 0;
  for (long long k = 0; k < max_steps; k += kChunk) {
    st.step(kChunk);
    st.download(s);
    const std::vector<LoadSample> samples = st.take_load_samples();
    if (samples.size() != static_cast<std::size_t>(kChunk))
      throw std::logic_error("virtual laboratory: no load sample");
    const double travel = speed * st.time();
    if (travel < settle) continue;
    // The fixtures' forces averaged over the chunk's steps: a rigid roller on one particle per
    // row rattles from step to step.
    LoadSample mean = samples.back();
    for (std::size_t l = 0; l < mean.legs.size(); ++l) {
      physics::Vec3 f{0, 0, 0};
      for (const LoadSample& q : samples) f = f + q.legs[l].force;
      mean.legs[l].force = (1.0 / kChunk) * f;
    }
    r.push_back(read(s, mean, travel));
    if (r.back().force > c.peak) c.peak = r.back().force, at_peak = r.size() - 1;
    // Failed: the first fall to 80% of the peak once bonds have broken (a brittle specimen's first crack; what a
    // broken specimen carries afterwards, jammed against the fixtures, does not count).
    // The rattle of the first contacts falls as far, but breaks no bond.
    if (c.peak > 0 && r.back().force < 0.8 * c.peak && st.broken_bonds() > 0) break;
  }
  auto slope = [&](auto x_of, auto y_of) {
    std::vector<std::array<double, 2>> xy;
    for (std::size_t k = 0; k <= at_peak && k < r.size(); ++k)
      if (r[k].force < 0.5 * c.peak) xy.push_back({x_of(r[k]), y_of(r[k])});
    return xy.size() >= 3 ? least_squares_line(xy).slope : 0.0;
  };
  c.stiffness = slope([](const Reading& q) { return q.deformation; }, [](const Reading& q) { return q.force; });
  c.lateral_slope = slope([](const Reading& q) { return q.deformation; }, [](const Reading& q) { return q.lateral; });
  return c;
}

// Mean of `coord` over the particles that `pick` selects.
template <class Pick, class Coord>
double mean_of(const HostState& s, Pick pick, Coord coord) {
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (pick(i)) sum += coord(s.x[i]), ++n;
  if (n == 0) throw std::logic_error("virtual laboratory: an empty probe");
  return sum / n;
}

// The lattice section of `rows` rows and `layers` layers (docs/calibration.md).
LatticeSection lattice_section(int rows, int layers, double D) {
  LatticeSection sec;
  sec.columns = rows * layers;
  const double line = D * D / std::sqrt(2.0), layer = D * std::sqrt(2.0 / 3.0);
  sec.area = sec.columns * line;
  for (int k = 0; k < layers; ++k) {
    const double z = (k - 0.5 * (layers - 1)) * layer;
    sec.inertia += rows * line * z * z;
  }
  return sec;
}

physics::SimParams lab_params(const IceMaterial& m, double D, const HostState& s) {
  physics::SimParams p = make_params(m, D, lab_numerics(), s);
  p.structure = structure_contact_params(p, 0.0);  // frictionless fixtures
  p.structure.crush_force = 0.0;                   // that never crush the specimen (it crushes in itself)
  return p;
}

// `continuing`: the fixture the specimen has just been consolidated in, rebuilt for the next
// stage; its walls carry the consolidation's contacts (overlaps of F / k), which are no setup
// fault, so they are not checked against the ice.
// `travel`: how far a fixture may move in the test (its contacts are searched that far from
// where it starts, plus a quarter metre).
std::unique_ptr<Stepper> lab_stepper(Backend backend, const HostState& s, const physics::SimParams& p, Structure st,
                                     bool continuing = false, double travel = 0.0) {
  st.friction = 0.0;
  st.search_margin = 0.25 + travel;
  if (!continuing) check_legs_clear_of_ice(st, s, p.particle.radius);
  StepperOptions o;
  o.structure = std::move(st);
  o.sample_every = 1;
  return make_stepper(backend, s, p, o);
}

}  // namespace

SpecimenResult three_point_bending(const IceMaterial& m, double D, double h, Backend backend,
                                   const BendingSetup& setup) {
  const double R = 0.5 * D;
  SheetSpec spec;
  spec.diameter = D;
  spec.thickness = h;
  // A span of an even number of diameters. Each roller lies a quarter diameter off a particle
  // column: the rows of the hexagonal packing alternate between particles a quarter before and
  // a quarter after it, so every row touches the roller at once, the same way; four rows, so
  // that the rows' sideways pushes (alternating in x) cancel.
  const int half = std::max(2, static_cast<int>(std::lround(0.5 * setup.span_over_thickness * h / D)));
  const double span = 2.0 * half * D;
  spec.length = span + 3.0 * D;
  spec.width = 4.0 * D * std::sqrt(3.0) / 2.0 + 1e-9;
  HostState s;
  build_sheet(spec, s);
  double zmin = 1e9, zmax = -1e9;
  for (const auto& x : s.x) zmin = std::min(zmin, x.z), zmax = std::max(zmax, x.z);
  const double x0 = R + 1.25 * D, x1 = x0 + span, xm = 0.5 * (x0 + x1);
  // A roller touches a particle a quarter diameter off its axis: its centre at
  // sqrt(D^2 - D^2/16) from the particle's.
  const double reach = std::sqrt(D * D - D * D / 16.0);
  const double y0 = -D, y1 = spec.width + D;  // the rollers reach past both sides
  Structure st;
  add_fixture(st, {x0, y0, zmin - reach - kGap}, {x0, y1, zmin - reach - kGap}, R, {0, 0, 0});
  add_fixture(st, {x1, y0, zmin - reach - kGap}, {x1, y1, zmin - reach - kGap}, R, {0, 0, 0});
  add_fixture(st, {xm, y0, zmax + reach + kGap}, {xm, y1, zmax + reach + kGap}, R, {0, 0, -setup.speed});
  const physics::SimParams p = lab_params(m, D, s);
  auto stp = lab_stepper(backend, s, p, st);
  HostState out = s;
  auto bottom = [&](double xc) {
    return [&, xc](std::size_t i) { return s.x[i].z < zmin + 1e-6 && std::abs(s.x[i].x - xc) < 0.6 * D; };
  };
  auto z_of = [](const physics::Vec3& x) { return x.z; };
  auto sag = [&](const HostState& hs) {
    const double zs = 0.5 * (mean_of(hs, bottom(x0), z_of) + mean_of(hs, bottom(x1), z_of));
    return zs - mean_of(hs, bottom(xm), z_of);
  };
  const double sag0 = sag(s);
  const double b = spec.width;
  // Far beyond the elastic deflection at failure, sigma L^2 / (6 E h).
  const double elastic = m.tensile_factor * m.flexural_strength * span * span / (6.0 * m.youngs_modulus * h);
  const bool elastic_test = setup.elastic_only > 0;
  const double travel = elastic_test ? setup.elastic_only * elastic : 10.0 * elastic + 0.05;
  const double settle = 0.1 * elastic;
  const Curve c =
      load(*stp, out, setup.speed, travel, settle, [&](const HostState& hs, const LoadSample& ls, double travel) {
        return Reading{travel, ls.legs[2].force.z, sag(hs) - sag0, 0.0};
      });
  SpecimenResult r;
  r.peak_force = c.peak;
  r.strength = 3.0 * c.peak * span / (2.0 * b * h * h);
  r.stiffness = c.stiffness;
  r.modulus = c.stiffness * span * span * span / (48.0 * b * h * h * h / 12.0);
  r.span = span;
  const SheetLayout l = sheet_layout(spec);
  r.section = lattice_section(l.ny, l.layers, D);
  r.particles = static_cast<int>(s.size());
  r.layers = l.layers;
  return r;
}

SpecimenResult uniaxial_compression(const IceMaterial& m, double D, double h, Backend backend, int rows) {
  const double R = 0.5 * D;
  SheetSpec spec;
  spec.diameter = D;
  spec.thickness = h;
  spec.length = 2.0 * h + D;
  const double row = D * std::sqrt(3.0) / 2.0;
  spec.width = (rows > 0 ? rows * row : std::max(h, 3.0 * row)) + 1e-9;
  HostState s;
  build_sheet(spec, s);
  physics::Vec3 lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (const auto& x : s.x) {
    lo = {std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
    hi = {std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
  }
  const double speed = 0.01;
  // Platens: the flat end faces of two wide cylinders along x (base contact, normal +-x).
  const double yc = 0.5 * (lo.y + hi.y), zc = 0.5 * (lo.z + hi.z);
  const double pr = std::max(hi.y - lo.y, hi.z - lo.z) + 2 * D, depth = 4 * D;
  Structure st;
  add_fixture(st, {lo.x - R - kGap - depth, yc, zc}, {lo.x - R - kGap, yc, zc}, pr, {0, 0, 0});
  add_fixture(st, {hi.x + R + kGap, yc, zc}, {hi.x + R + kGap + depth, yc, zc}, pr, {-speed, 0, 0});
  const physics::SimParams p = lab_params(m, D, s);
  auto stp = lab_stepper(backend, s, p, st);
  HostState out = s;
  const double len = hi.x - lo.x, xc = 0.5 * (lo.x + hi.x);
  auto end = [&](bool high) {
    return [&, high](std::size_t i) { return high ? s.x[i].x > hi.x - 0.6 * D : s.x[i].x < lo.x + 0.6 * D; };
  };
  auto x_of = [](const physics::Vec3& x) { return x.x; };
  auto length = [&](const HostState& hs) { return mean_of(hs, end(true), x_of) - mean_of(hs, end(false), x_of); };
  // Width and thickness at mid-length, from the particles on the lateral faces.
  auto mid = [&](std::size_t i) { return std::abs(s.x[i].x - xc) < 0.5 * h; };
  auto extent = [&](const HostState& hs, auto coord, double a, double b) {
    return mean_of(
               hs, [&](std::size_t i) { return mid(i) && coord(s.x[i]) > b - 0.6 * D; }, coord) -
           mean_of(
               hs, [&](std::size_t i) { return mid(i) && coord(s.x[i]) < a + 0.6 * D; }, coord);
  };
  auto y_of = [](const physics::Vec3& x) { return x.y; };
  auto z_of = [](const physics::Vec3& x) { return x.z; };
  const double len0 = length(s), w0 = extent(s, y_of, lo.y, hi.y), t0 = extent(s, z_of, lo.z, hi.z);
  const double elastic = m.compressive_strength * len / m.youngs_modulus;
  const Curve c = load(*stp, out, speed, 10.0 * elastic + 0.02, 0.02 * elastic,
                       [&](const HostState& hs, const LoadSample& ls, double travel) {
                         const double lateral = 0.5 * ((extent(hs, y_of, lo.y, hi.y) - w0) / w0 +
                                                       (t0 > 0.5 * D ? (extent(hs, z_of, lo.z, hi.z) - t0) / t0
                                                                     : (extent(hs, y_of, lo.y, hi.y) - w0) / w0));
                         return Reading{travel, ls.legs[1].force.x, len0 - length(hs), lateral};
                       });
  SpecimenResult r;
  r.peak_force = c.peak;
  r.strength = c.peak / (spec.width * h);
  r.stiffness = c.stiffness;
  r.modulus = c.stiffness * len0 / (spec.width * h);
  r.poisson = c.lateral_slope * len0;  // lateral strain per axial strain (deformation / len0)
  r.span = len0;
  const SheetLayout l = sheet_layout(spec);
  r.section = lattice_section(l.ny, l.layers, D);
  r.particles = static_cast<int>(s.size());
  r.layers = l.layers;
  return r;
}

CalibrationResult calibrate(const IceMaterial& target, double D, double h, Backend b, double tol, int max_it) {
  CalibrationResult r;
  r.material = target;
  // From the default factors, whatever the scene holds: the result depends on the targets and
  // the resolution only.
  const IceMaterial defaults;
  r.material.tensile_factor = defaults.tensile_factor;
  r.material.shear_factor = defaults.shear_factor;
  r.material.compressive_factor = defaults.compressive_factor;
  for (int it = 0; it < max_it; ++it) {
    CalibrationStep stp{r.material.tensile_factor, r.material.shear_factor, r.material.compressive_factor,
                        three_point_bending(r.material, D, h, b), uniaxial_compression(r.material, D, h, b)};
    r.steps.push_back(stp);
    const double ef = stp.flexural.strength / target.flexural_strength;
    const double ec = stp.compressive.strength / target.compressive_strength;
    if (std::abs(ef - 1.0) <= tol && std::abs(ec - 1.0) <= tol) {
      r.converged = true;
      return r;
    }
    if (!(ef > 0) || !(ec > 0)) return r;  // a specimen that carried nothing: report, do not divide
    // Macro strengths scale about linearly with the bond strengths (brittle bonds); the
    // compressive strength is carried by the bonds' shear and compressive strengths together.
    if (std::abs(ef - 1.0) > tol) r.material.tensile_factor /= ef;
    if (std::abs(ec - 1.0) > tol) {
      r.material.shear_factor /= ec;
      r.material.compressive_factor /= ec;
    }
  }
  return r;
}

namespace {
// A rigid frictionless member of leg `leg` (a fixture made of several members).
void add_member(Structure& st, int leg, physics::Vec3 a, physics::Vec3 b, double r) {
  st.members.push_back(physics::Member{a, b, r, r, physics::kMemberCylinder, leg});
}
int add_fixture_leg(Structure& st, const std::string& name) {
  LegSpec leg;
  leg.name = name;
  st.legs.push_back(leg);
  return static_cast<int>(st.legs.size()) - 1;
}

// ridge.freeze = "settled": the consolidated rubble freezes where it lies, before the test.
int freeze_after_consolidation(const KeelSpecimen& k, double D, HostState& settled) {
  if (!k.freeze_settled) return 0;
  return freeze_settled_bonds(settled, k.body, D, k.freeze_strength, k.freeze_gap);
}
}  // namespace

KeelSpecimen keel_specimen(double D, const RidgeSpec& ridge, double bsize, double phi, const ShearBoxSetup& setup) {
  if (!(bsize >= 2 * D)) throw std::invalid_argument("shear box: blocks of at least two particle diameters");
  SheetSpec spec;
  spec.diameter = D;
  spec.length = setup.blocks_long * bsize;
  spec.width = setup.blocks_wide * bsize;
  spec.thickness = setup.blocks_high * bsize;
  if (!(setup.bedding_deg >= 0 && setup.bedding_deg <= 90))
    throw std::invalid_argument("shear box: the bedding angle must be in [0, 90] degrees");
  if (setup.bedding_deg != 0 && ridge.random_block_lattice)
    throw std::invalid_argument(
        "shear box: a bedding angle has no use with ridge.block_lattice = \"random\" (the rubble has no layers)");
  HostState lattice;
  build_sheet(spec, lattice);
  KeelSpecimen k;
  k.lo = {1e9, 1e9, 1e9}, k.hi = {-1e9, -1e9, -1e9};
  auto grow = [](physics::Vec3& lo, physics::Vec3& hi, const physics::Vec3& x) {  // the extent, to hold x
    lo = {std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
    hi = {std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
  };
  for (const auto& x : lattice.x) grow(k.lo, k.hi, x);
  const physics::Vec3 flat_lo = k.lo, flat_hi = k.hi;
  std::vector<RubbleSite> sites;
  if (setup.bedding_deg == 0) {
    for (const auto& x : lattice.x) sites.push_back({x, 1, rubble_block(x.x, x.y, x.z, bsize, ridge.seed)});
  } else {
    // A lattice wide enough for the turned box, turned about y through its centre onto the
    // box's; the sites inside the box (the lattice's extent above) are the specimen's, each
    // of the block its lattice position falls in, so that the blocks turn with the layers.
    // The turned layers meet the box's faces at any phase: of 8 x 8 shifts of the lattice
    // (over one diameter along it and two layers across) the one that keeps the most sites
    // is cut, and the box then closes on what it kept (its faces move in by less than a
    // lattice spacing), so that no wall starts a gap away from the rubble.
    const double th = setup.bedding_deg * M_PI / 180.0, c = std::cos(th), sn = std::sin(th);
    SheetSpec wide = spec;
    wide.length = spec.length * std::abs(c) + spec.thickness * std::abs(sn) + 4 * D;
    wide.thickness = spec.length * std::abs(sn) + spec.thickness * std::abs(c) + 4 * D;
    HostState turned;
    build_sheet(wide, turned);
    physics::Vec3 wlo{1e9, 1e9, 1e9}, whi{-1e9, -1e9, -1e9};
    for (const auto& x : turned.x) grow(wlo, whi, x);
    const physics::Vec3 wc = 0.5 * (wlo + whi), bc = 0.5 * (k.lo + k.hi);
    const double tol = 1e-9 * D, layer = D * std::sqrt(2.0 / 3.0);
    auto cut = [&](double du, double dw, std::vector<RubbleSite>* out) {
      int kept = 0;
      for (const auto& x : turned.x) {
        const physics::Vec3 q = x - wc + physics::Vec3{du, 0, dw};
        const physics::Vec3 p = bc + physics::Vec3{c * q.x + sn * q.z, q.y, -sn * q.x + c * q.z};
        if (p.x < k.lo.x - tol || p.x > k.hi.x + tol || p.y < k.lo.y - tol || p.y > k.hi.y + tol ||
            p.z < k.lo.z - tol || p.z > k.hi.z + tol)
          continue;
        ++kept;
        if (out) out->push_back({p, 1, rubble_block(x.x, x.y, x.z, bsize, ridge.seed)});
      }
      return kept;
    };
    int most = -1;
    double best_u = 0, best_w = 0;
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 8; ++b) {
        const double du = a * D / 8, dw = b * 2 * layer / 8;
        const int n = cut(du, dw, nullptr);
        if (n > most) most = n, best_u = du, best_w = dw;
      }
    cut(best_u, best_w, &sites);
    k.lo = {1e9, 1e9, 1e9}, k.hi = {-1e9, -1e9, -1e9};
    for (const RubbleSite& st : sites) grow(k.lo, k.hi, st.x);
  }
  // The lattice sites the box would hold, so that the porosity is one of the box's volume:
  // the flat lattice's count, and for a turned one that count in the closed box's volume
  // (each extent + D), whose ragged faces hold fewer sites than their volume.
  auto volume = [D](const physics::Vec3& lo, const physics::Vec3& hi) {
    return (hi.x - lo.x + D) * (hi.y - lo.y + D) * (hi.z - lo.z + D);
  };
  const double reference = static_cast<double>(lattice.x.size()) * volume(k.lo, k.hi) / volume(flat_lo, flat_hi);
  const physics::Vec3 lo = k.lo, hi = k.hi;
  auto inside = [&](int, const physics::Vec3& q) {
    return q.x >= lo.x && q.x <= hi.x && q.y >= lo.y && q.y <= hi.y && q.z >= lo.z && q.z <= hi.z;
  };
  if (ridge.random_block_lattice)
    fill_blocks_randomly(sites, {}, D, bsize, ridge.seed, inside);
  else
    loosen_blocks(sites, {}, D, ridge.block_tilt_deg, ridge.seed, inside);
  keep_rubble_share(sites, reference, (1.0 - ridge.porosity) / phi, phi, ridge.seed, ridge.random_block_lattice);
  std::vector<long long> group;
  std::unordered_map<std::uint64_t, long long> block_number;
  for (const RubbleSite& st : sites) {
    k.state.add_particle(st.x);
    group.push_back(block_number.emplace(st.block, static_cast<long long>(block_number.size())).first->second);
  }
  k.freeze_bonds =
      bond_bodies(k.state, group, D, ridge.freeze_settled ? 0.0 : ridge.freeze_bond_strength, ridge.freeze_gap);
  k.freeze_settled = ridge.freeze_settled;
  k.freeze_strength = ridge.freeze_bond_strength;
  k.freeze_gap = ridge.freeze_gap;
  k.body = std::move(group);
  k.blocks = static_cast<int>(block_number.size());
  k.porosity = 1.0 - phi * static_cast<double>(k.state.size()) / reference;
  return k;
}

KeelStrength keel_direct_shear(const IceMaterial& m, double D, const RidgeSpec& ridge, double bsize, double phi,
                               Backend backend, const ShearBoxSetup& setup) {
  return keel_direct_shear(m, D, keel_specimen(D, ridge, bsize, phi, setup), backend, setup);
}

KeelStrength keel_direct_shear(const IceMaterial& m, double D, const KeelSpecimen& specimen, Backend backend,
                               const ShearBoxSetup& setup) {
  if (setup.normal_stresses.size() < 2) throw std::invalid_argument("shear box: at least two normal stresses");
  const double R = 0.5 * D;
  const HostState& s = specimen.state;
  const physics::Vec3 lo = specimen.lo, hi = specimen.hi;
  const auto started = std::chrono::steady_clock::now();
  KeelStrength out;
  out.freeze_bonds = specimen.freeze_bonds;
  out.particles = static_cast<int>(s.size());
  out.blocks = specimen.blocks;
  out.porosity = specimen.porosity;

  // The box inside its walls, and the walls: rods of radius D along y stacked in each half's
  // end walls (the upper half's moving), flat faces of wide cylinders under the box, on its
  // sides and, as the servo platen, on top.
  const double xl = lo.x - R - kGap, xh = hi.x + R + kGap, yl = lo.y - R - kGap, yh = hi.y + R + kGap;
  const double zb = lo.z - R - kGap, zt = hi.z + R + kGap;
  out.box_length = xh - xl, out.box_width = yh - yl, out.box_height = zt - zb;
  const double travel = setup.travel_fraction * out.box_length;
  const double rr = D, settle_time = 0.2;
  const double approach = setup.speed * settle_time;  // the upper half's trailing wall starts this far back
  const double xc = 0.5 * (xl + xh), yc = 0.5 * (yl + yh), zc = 0.5 * (zb + zt), depth = 4 * D;
  const double wide = 0.5 * std::hypot(out.box_length + 2 * (travel + approach) + 4 * D, out.box_height) + D;
  const double wide_plan = 0.5 * std::hypot(out.box_length + 2 * (travel + approach) + 4 * D, out.box_width) + D;
  // Each half's rods touch one another and stay on their side of the halves' plane: the
  // nearest touches it from its side, the others stack outwards past the floor or the lid
  // (rods that crossed the plane would drag the other half's rubble with them).
  const int rods = std::max(1, static_cast<int>(std::ceil(0.5 * out.box_height / (2 * rr))));
  const double z_mid = zb + 0.5 * out.box_height;
  double specimen_mass = 0;
  {
    const physics::SimParams probe = lab_params(m, D, s);
    specimen_mass = probe.particle.mass * static_cast<double>(s.size());
  }
  for (std::size_t k = 0; k < setup.normal_stresses.size(); ++k) {
    const double sigma = setup.normal_stresses[k];
    if (!(sigma > 0)) throw std::invalid_argument("shear box: normal stresses must be positive");
    const double N = sigma * out.box_length * out.box_width;
    // The box with its platen's face at z_platen; the upper half fixed (consolidation) or
    // moving (shear).
    auto box = [&](double z_platen, bool shearing) {
      Structure st;
      const int lower = add_fixture_leg(st, "lower_half"), upper = add_fixture_leg(st, "upper_half");
      const int platen = add_fixture_leg(st, "platen");
      st.legs[upper].prescribed.enabled = shearing;
      st.legs[upper].prescribed.velocity = {setup.speed, 0, 0};
      // The servo: a preload N downwards, a soft spring (N per 10 m, so the normal force drifts
      // by 1% per 0.1 m of dilation), a dashpot that carries 5% of N when the platen moves at
      // the shear speed (a dilating specimen feels little more than N), and the specimen's mass.
      auto& c = st.legs[platen].compliant;
      c.enabled = true;
      c.direction = {0, 0, -1};
      c.preload = N;
      c.mass = specimen_mass;
      c.stiffness = N / 10.0;
      c.damping_ratio = (0.05 * N / setup.speed) / (2.0 * std::sqrt(c.stiffness * c.mass));
      for (int h = 0; h < 2; ++h)
        for (int q = 0; q < rods; ++q) {
          const double z = h ? z_mid + rr + 2 * rr * q : z_mid - rr - 2 * rr * q;
          const int leg = h ? upper : lower;
          const double back = h && shearing ? approach : 0.0;
          add_member(st, leg, {xl - rr - back, yl - D, z}, {xl - rr - back, yh + D, z}, rr);
          add_member(st, leg, {xh + rr, yl - D, z}, {xh + rr, yh + D, z}, rr);
        }
      add_member(st, lower, {xc, yc, zb - depth}, {xc, yc, zb}, wide_plan);
      add_member(st, lower, {xc, yl - depth, zc}, {xc, yl, zc}, wide);
      add_member(st, lower, {xc, yh, zc}, {xc, yh + depth, zc}, wide);
      add_member(st, platen, {xc, yc, z_platen}, {xc, yc, z_platen + depth}, wide_plan);
      return st;
    };
    const physics::SimParams p = lab_params(m, D, s);
    const double dt = p.step.dt;
    // Consolidation: the platen presses the rubble under the normal load until it has stopped
    // (its mean speed over 0.05 s below 2% of the shear speed), at most kConsolidationTime.
    HostState settled = s;
    int settled_bonds = 0, plane_bonds = 0;
    double plane_cohesion = 0;
    double z_platen = zt;
    {
      auto stp = lab_stepper(backend, s, p, box(zt, false), false, kConsolidationReach * out.box_height);
      const long long window = std::max<long long>(kChunk, static_cast<long long>(0.05 / dt));
      double last = 0;
      for (long long n = 0; n * dt < kConsolidationTime; n += window) {
        stp->step(static_cast<int>(window));
        const std::vector<LoadSample> samples = stp->take_load_samples();
        const double now = samples.back().legs[2].offset.z;
        if (n > 0 && std::abs(now - last) < 0.02 * setup.speed * window * dt) {
          last = now;
          break;
        }
        last = now;
      }
      stp->download(settled);
      settled_bonds = freeze_after_consolidation(specimen, D, settled);
      // The cohesion the freeze bonds across the halves' plane could carry: each breaks in
      // shear at strength tau A_b (bond_law_holding's shear mode ratio reaching 1).
      const PlaneBonds across = freeze_bonds_across(settled, specimen.body, z_mid);
      plane_bonds = across.count;
      plane_cohesion = across.strength * p.bond.tau * p.bond.area / (out.box_length * out.box_width);
      // The platen again just above the rubble's top (no overlap at the start).
      double top = -1e300;
      for (const auto& x : settled.x) top = std::max(top, x.z);
      z_platen = std::min(zt, top + R + kGap);
    }
    const Structure shear_box = box(z_platen, true);
    const int upper = 1, platen = 2;
    // The upper half travels `travel + approach`; the platen rises or sinks with the rubble.
    auto stp = lab_stepper(backend, settled, p, shear_box, true,
                           std::max(travel + approach, kConsolidationReach * out.box_height));
    const long long steps = static_cast<long long>((travel + approach) / (setup.speed * dt)) + 1;
    ShearPoint pt;
    pt.settled_freeze_bonds = settled_bonds;
    pt.plane_freeze_bonds = plane_bonds;
    pt.plane_bond_cohesion = plane_cohesion;
    pt.consolidation = zt - z_platen;
    // The rubble's mass stays; its height shrinks by the consolidation.
    pt.porosity_consolidated = 1.0 - (1.0 - out.porosity) * out.box_height / (out.box_height - pt.consolidation);
    double sum_sigma = 0;
    int readings = 0;
    std::vector<std::array<double, 2>> rise;  // (travel, the platen's rise) at each reading
    HostState now = settled;                  // the rubble at each reading, for the damping's drag
    for (long long n = 0; n < steps; n += kChunk) {
      stp->step(kChunk);
      const std::vector<LoadSample> samples = stp->take_load_samples();
      if (samples.empty()) throw std::logic_error("shear box: no load sample");
      double T = 0, Nz = 0;
      physics::Vec3 f[3] = {};
      for (const LoadSample& q : samples) {
        T -= q.legs[upper].force.x, Nz += q.legs[platen].force.z;
        for (int leg = 0; leg < 3; ++leg) f[leg] = f[leg] + q.legs[leg].force;
      }
      const double ns = static_cast<double>(samples.size());
      T /= ns;
      Nz /= ns;
      const double moved = setup.speed * stp->time() - approach;  // the upper half's travel past the specimen
      if (moved <= 0) continue;
      // The lab damping (-m c_lin v on every particle, lab_numerics) resists the rubble that
      // the upper walls carry along at the shear speed: a drag of up to half the specimen's
      // mass times c_lin v (0.04-0.09 kPa at the 12x6x6 box's peaks), which the walls push
      // against as well as the plane. The plane's shear is the walls' push less that drag.
      stp->download(now);
      double upper_v = 0, all_v = 0;
      for (std::size_t i = 0; i < now.size(); ++i) {
        all_v += now.v[i].x;
        if (now.x[i].z > z_mid) upper_v += now.v[i].x;
      }
      const double drag_per_v = p.particle.mass * p.step.damp_lin;
      const double upper_drag = drag_per_v * upper_v;
      const double area = out.box_width * (out.box_length - moved);
      const double tau = (T - upper_drag) / area;
      sum_sigma += Nz / area;
      ++readings;
      rise.push_back({moved, samples.back().legs[platen].offset.z});  // along -z: a rise is positive
      if (setup.curve) {
        ShearCurveRow row;
        row.test = k;
        row.travel = moved, row.shear_stress = tau, row.normal_stress = Nz / area;
        row.platen_rise = samples.back().legs[platen].offset.z;  // the offset is along -z: a rise is positive
        row.lower_half = f[0] * (1.0 / ns), row.upper_half = f[1] * (1.0 / ns), row.platen = f[2] * (1.0 / ns);
        row.upper_drag = upper_drag, row.total_drag = drag_per_v * all_v;
        setup.curve(row);
      }
      if (tau > pt.peak_shear) {
        pt.peak_shear = tau;
        pt.peak_drag_shear = upper_drag / area;
        pt.normal_stress = Nz / area;
        pt.travel_at_peak = moved;
        pt.dilation = samples.back().legs[platen].offset.z;  // the offset is along -z: a rise is positive
      }
    }
    pt.mean_normal_stress = readings ? sum_sigma / readings : 0.0;
    pt.dilation_rate = slope_near(rise, pt.travel_at_peak, setup.peak_rate_travel);
    // A test whose shear never rose (the platen bore on nothing, or the rubble never took the
    // shear) has no peak to fit: refused, never fitted into a cohesion of NaN.
    if (!(pt.peak_shear > 0.0) || !(pt.normal_stress > 0.0)) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "shear test %zu at %.3g kPa: no shear peak (the specimen's %zu particles carried no load across "
                    "the plane; a bigger box, --box)",
                    k + 1, sigma / 1e3, s.size());
      throw std::invalid_argument(why);  // a specimen that cannot be tested: bad input, as a box too small
    }
    out.points.push_back(pt);
    if (setup.progress)
      setup.progress(k, setup.normal_stresses.size(), pt,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  }
  // tau = c + sigma tan(phi), least squares.
  std::vector<std::array<double, 2>> xy;
  for (const ShearPoint& q : out.points) xy.push_back({q.normal_stress, q.peak_shear});
  const Line line = least_squares_line(xy);
  out.cohesion = line.intercept;
  out.friction_angle_deg = std::atan(line.slope) * 180.0 / M_PI;
  for (const ShearPoint& q : out.points) out.plane_bond_cohesion += q.plane_bond_cohesion;
  out.plane_bond_cohesion /= static_cast<double>(out.points.size());
  return out;
}

PlaneBonds freeze_bonds_across(const HostState& s, const std::vector<long long>& body, double z_plane) {
  if (body.size() != s.size()) throw std::invalid_argument("freeze_bonds_across: one body per particle");
  PlaneBonds out;
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    const BondPair& b = s.bonds[k];
    if (s.bond_state[k].status == physics::kBondBroken) continue;
    if (body[static_cast<std::size_t>(b.i)] == body[static_cast<std::size_t>(b.j)]) continue;  // inside a block
    const double zi = s.x[static_cast<std::size_t>(b.i)].z, zj = s.x[static_cast<std::size_t>(b.j)].z;
    if ((zi < z_plane) == (zj < z_plane)) continue;
    ++out.count;
    out.strength += b.strength;
  }
  return out;
}

ShareSolve solve_freeze_share(const std::function<double(double)>& measure, double c_target, double start,
                              double abs_tol, double rel_tol, int max_trials) {
  if (!(c_target > 0) || !(start > 0 && start <= 1) || max_trials < 1)
    throw std::invalid_argument("solve_freeze_share: a positive target, a start in (0, 1], one trial at least");
  ShareSolve s;
  double share = start;
  const double tol = std::max(abs_tol, rel_tol * c_target);
  for (int n = 0; n < max_trials; ++n) {
    s.trials.push_back({share, measure(share)});
    const ShareTrial& now = s.trials.back();
    if (std::abs(now.cohesion - c_target) <= tol) {
      s.converged = true;
      break;
    }
    double next = now.cohesion > 0 ? share * c_target / now.cohesion : 4.0 * share;
    if (s.trials.size() >= 2) {
      const ShareTrial& before = s.trials[s.trials.size() - 2];
      if (now.share != before.share) {
        const double slope = (now.cohesion - before.cohesion) / (now.share - before.share);
        if (slope > 0) next = now.share + (c_target - now.cohesion) / slope;
      }
    }
    next = std::clamp(next, 0.25 * share, 4.0 * share);
    next = std::min(next, 1.0);
    if (next == share) break;  // at the cap of 1 and still short: no share gives the target
    share = next;
  }
  return s;
}

void fit_compression_line(KeelBiaxial& k) {
  k.cohesion = k.friction_angle_deg = std::nan("");
  std::vector<std::array<double, 2>> xy;
  for (const BiaxialPoint& q : k.points) xy.push_back({q.confining_stress, q.peak_axial_stress});
  const Line line = least_squares_line(xy);
  const double a = line.intercept, b = line.slope;
  // No line (one point, one confining stress), or a slope of zero or less: no Mohr-Coulomb material.
  if (!(b > 0)) return;
  k.friction_angle_deg = 2.0 * std::atan(std::sqrt(b)) * 180.0 / M_PI - 90.0;
  k.cohesion = a / (2.0 * std::sqrt(b));
}

double taylor_friction_angle_deg(double tau, double sigma, double dilation_rate) {
  return std::atan(tau / sigma - dilation_rate) * 180.0 / M_PI;
}

double rowe_friction_angle_deg(double s1, double s3, double dilatancy) {
  if (!(dilatancy > 0)) return std::nan("");
  return 2.0 * std::atan(std::sqrt(s1 / (s3 * dilatancy))) * 180.0 / M_PI - 90.0;
}

double slope_near(const std::vector<std::array<double, 2>>& xy, double x0, double half_width) {
  std::vector<std::array<double, 2>> near;
  for (const auto& q : xy)
    if (std::abs(q[0] - x0) <= half_width) near.push_back(q);
  return near.size() >= 3 ? least_squares_line(near).slope : std::nan("");
}

double secant_friction_angle_deg(double s1, double s3) { return std::asin((s1 - s3) / (s1 + s3)) * 180.0 / M_PI; }

double failure_plane_normal_stress(double s1, double s3) {
  return 0.5 * (s1 + s3) - 0.5 * (s1 - s3) * (s1 - s3) / (s1 + s3);
}

double mohr_coulomb_major_stress(double c, double phi_deg, double sigma_3) {
  const double t = std::tan(M_PI / 4 + 0.5 * phi_deg * M_PI / 180.0);
  return sigma_3 * t * t + 2.0 * c * t;
}

KeelBiaxial keel_biaxial(const IceMaterial& m, double D, const KeelSpecimen& specimen, Backend backend,
                         const BiaxialSetup& setup) {
  if (setup.confining_stresses.empty()) throw std::invalid_argument("biaxial test: at least one confining stress");
  const auto started = std::chrono::steady_clock::now();
  const double R = 0.5 * D;
  const HostState& s = specimen.state;
  const physics::Vec3 lo = specimen.lo, hi = specimen.hi;
  const double xl = lo.x - R - kGap, xh = hi.x + R + kGap, yl = lo.y - R - kGap, yh = hi.y + R + kGap;
  const double zb = lo.z - R - kGap, zt = hi.z + R + kGap;
  const double L = xh - xl, W = yh - yl, H = zt - zb;
  const double xc = 0.5 * (xl + xh), yc = 0.5 * (yl + yh), zc = 0.5 * (zb + zt), depth = 4 * D;
  // Faces wide enough for the moving walls: the plan (L, W), the sides (L, H), the ends (W, H).
  const double plan = 0.5 * std::hypot(L, W) + D, side = 0.5 * std::hypot(L, H) + D, end = 0.5 * std::hypot(W, H) + D;
  const physics::SimParams p = lab_params(m, D, s);
  const double dt = p.step.dt, mass = p.particle.mass * static_cast<double>(s.size());
  KeelBiaxial out;
  for (std::size_t k = 0; k < setup.confining_stresses.size(); ++k) {
    const double sigma3 = setup.confining_stresses[k];
    if (!(sigma3 > 0)) throw std::invalid_argument("biaxial test: confining stresses must be positive");
    // The servos (as the shear box's platen): a preload, a soft spring (the load per 10 m), a
    // dashpot that carries 5% of the load at the platen's speed, and 2% of the specimen's mass:
    // the peak comes within a few millimetres of strain, and a wall of the specimen's mass let
    // sigma_3 rise six to eight times before it moved (measured on ridge-small's rubble); 2% is
    // still a dozen particles' mass, so its contacts ring slower than the particles' that set dt.
    auto servo = [&](LegSpec& leg, physics::Vec3 dir, double load) {
      auto& c = leg.compliant;
      c.enabled = true;
      c.direction = dir;
      c.preload = load;
      c.mass = 0.02 * mass;
      c.stiffness = load / 10.0;
      c.damping_ratio = (0.05 * load / setup.speed) / (2.0 * std::sqrt(c.stiffness * c.mass));
    };
    // The box with its platen's face at z_top and the servo wall's at x_end; the platen a servo
    // (consolidation) or driven down (compression).
    auto box = [&](double z_top, double x_end, bool compressing) {
      Structure st;
      const int fixed = add_fixture_leg(st, "box"), wall = add_fixture_leg(st, "servo_wall");
      const int platen = add_fixture_leg(st, "platen");
      servo(st.legs[wall], {-1, 0, 0}, sigma3 * W * (z_top - zb));
      if (compressing) {
        st.legs[platen].prescribed.enabled = true;
        st.legs[platen].prescribed.velocity = {0, 0, -setup.speed};
      } else {
        servo(st.legs[platen], {0, 0, -1}, sigma3 * (x_end - xl) * W);
      }
      add_member(st, fixed, {xc, yc, zb - depth}, {xc, yc, zb}, plan);
      add_member(st, fixed, {xc, yl - depth, zc}, {xc, yl, zc}, side);
      add_member(st, fixed, {xc, yh, zc}, {xc, yh + depth, zc}, side);
      add_member(st, fixed, {xl - depth, yc, zc}, {xl, yc, zc}, end);
      add_member(st, wall, {x_end, yc, zc}, {x_end + depth, yc, zc}, end);
      add_member(st, platen, {xc, yc, z_top}, {xc, yc, z_top + depth}, plan);
      return st;
    };
    constexpr int kWall = 1, kPlaten = 2;
    // Consolidation at sigma_3 on every moving face, until the platen has stopped (as the
    // shear box's).
    HostState settled = s;
    double z_top = zt, x_end = xh, consolidated_sigma3 = 0;
    int settled_bonds = 0;
    {
      auto stp = lab_stepper(backend, s, p, box(zt, xh, false), false, kConsolidationReach * (zt - zb));
      const long long window = std::max<long long>(kChunk, static_cast<long long>(0.05 / dt));
      double last = 0;
      for (long long n = 0; n * dt < kConsolidationTime; n += window) {
        stp->step(static_cast<int>(window));
        const std::vector<LoadSample> samples = stp->take_load_samples();
        const double now = samples.back().legs[kPlaten].offset.z;
        x_end = xh + samples.back().legs[kWall].offset.x;
        double Fx = 0;
        for (const LoadSample& q : samples) Fx += q.legs[kWall].force.x;
        consolidated_sigma3 = Fx / static_cast<double>(samples.size()) / (W * (zt + now - zb));
        const bool still = n > 0 && std::abs(now - last) < 0.02 * setup.speed * window * dt;
        last = now;
        if (still) break;
      }
      stp->download(settled);
      settled_bonds = freeze_after_consolidation(specimen, D, settled);
      double top = -1e300, right = -1e300;
      for (const auto& x : settled.x) top = std::max(top, x.z), right = std::max(right, x.x);
      z_top = std::min(zt, top + R + kGap);
      x_end = std::max(x_end, right + R + kGap);
    }
    BiaxialPoint pt;
    pt.settled_freeze_bonds = settled_bonds;
    pt.consolidation = zt - z_top;
    pt.consolidated_confining_stress = consolidated_sigma3;
    const double h0 = z_top - zb;
    auto stp = lab_stepper(backend, settled, p, box(z_top, x_end, true), true,
                           setup.strain * (z_top - zb) + kConsolidationReach * (zt - zb));
    const long long steps = static_cast<long long>(setup.strain * h0 / (setup.speed * dt)) + 1;
    const double length0 = x_end - xl;         // the specimen's length as the compression starts
    std::vector<std::array<double, 2>> swell;  // (axial strain, the wall's outward strain) at each reading
    double best = -1e300;
    for (long long n = 0; n < steps; n += kChunk) {
      stp->step(kChunk);
      const std::vector<LoadSample> samples = stp->take_load_samples();
      if (samples.empty()) throw std::logic_error("biaxial test: no load sample");
      double Fz = 0, Fx = 0;
      for (const LoadSample& q : samples) Fz += q.legs[kPlaten].force.z, Fx += q.legs[kWall].force.x;
      Fz /= static_cast<double>(samples.size());
      Fx /= static_cast<double>(samples.size());
      const double squeezed = setup.speed * stp->time();
      const double length = x_end + samples.back().legs[kWall].offset.x - xl, height = h0 - squeezed;
      const double s1 = Fz / (length * W), s3 = Fx / (height * W);
      swell.push_back({squeezed / h0, (length - length0) / length0});
      if (s1 - s3 > best) {  // the peak of the deviator
        best = s1 - s3;
        pt.peak_axial_stress = s1;
        pt.confining_stress = s3;
        pt.strain_at_peak = squeezed / h0;
      }
    }
    pt.dilatancy = slope_near(swell, pt.strain_at_peak, setup.peak_rate_strain);
    out.points.push_back(pt);
    if (setup.progress)
      setup.progress(k, setup.confining_stresses.size(), pt,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  }
  fit_compression_line(out);
  return out;
}

std::string calibration_json(const CalibrationResult& r, const std::string& scene, double D, double h, Backend b) {
  using nlohmann::json;
  auto specimen = [](const SpecimenResult& s) {
    return json{{"strength_pa", s.strength},        {"modulus_pa", s.modulus}, {"peak_force_n", s.peak_force},
                {"stiffness_n_per_m", s.stiffness}, {"poisson", s.poisson},    {"span_m", s.span},
                {"particles", s.particles},         {"layers", s.layers}};
  };
  json steps = json::array();
  for (const CalibrationStep& s : r.steps)
    steps.push_back({{"tensile_factor", s.tensile_factor},
                     {"shear_factor", s.shear_factor},
                     {"compressive_factor", s.compressive_factor},
                     {"three_point_bending", specimen(s.flexural)},
                     {"unconfined_compression", specimen(s.compressive)}});
  const IceMaterial& m = r.material;
  json j{{"icedem_calibration", 1},
         {"scene", scene},
         {"backend", b == Backend::kCuda ? "cuda" : "cpu"},
         {"particle_diameter_m", D},
         {"thickness_m", h},
         {"targets",
          {{"flexural_strength_pa", m.flexural_strength},
           {"compressive_strength_pa", m.compressive_strength},
           {"youngs_modulus_pa", m.youngs_modulus},
           {"poisson", m.poisson},
           {"bond_radius_ratio", m.bond_radius_ratio},
           {"softening_ratio", m.softening_ratio},
           {"bond_damping_ratio", m.bond_damping_ratio},
           {"crushing_factor", m.crushing_factor},
           {"restitution", m.restitution},
           {"friction", m.friction},
           {"density", m.density}}},
         {"converged", r.converged},
         {"iterations", steps}};
  if (r.converged)
    j["factors"] = {{"tensile_factor", m.tensile_factor},
                    {"shear_factor", m.shear_factor},
                    {"compressive_factor", m.compressive_factor}};
  return j.dump(2) + "\n";
}

}  // namespace icedem
