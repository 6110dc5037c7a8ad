#include "sim/scene/scene_toml.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "sim/io/run_folder.h"

namespace icedem::scene {
namespace {

namespace fs = std::filesystem;

std::string where(const toml::node* n, const std::string& file) {
  if (n && n->source().begin.line > 0) {
    const auto& src = n->source();
    const std::string f = src.path ? std::string(*src.path) : file;
    return f + ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
  }
  return file;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> d(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) d[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t prev = d[0];
    d[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cur = d[j];
      d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
      prev = cur;
    }
  }
  return d[b.size()];
}

std::string suggestion(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t bd = 1000;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(key, k);
    if (d < bd) bd = d, best = k;
  }
  if (!best.empty() && bd <= std::max<std::size_t>(2, key.size() / 3)) return " (did you mean '" + best + "'?)";
  std::string all;
  for (const auto& k : known) all += (all.empty() ? "" : ", ") + k;
  return " (known keys: " + all + ")";
}

// Reads one table, checks types and ranges, and rejects keys it was not asked for.
class Section {
 public:
  Section(const toml::table* t, std::string path, std::string file)
      : t_(t), path_(std::move(path)), file_(std::move(file)) {}

  const toml::node* node(const std::string& k) {
    known_.push_back(k);
    return t_ ? t_->get(k) : nullptr;
  }
  std::string key_path(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[noreturn]] void fail(const toml::node* n, const std::string& k, const std::string& why) const {
    throw SceneError(where(n ? n : t_, file_) + ": key '" + key_path(k) + "': " + why);
  }

  double num(const std::string& k, double def, std::function<bool(double)> ok = {}, const char* rule = "") {
    const toml::node* n = node(k);
    double v = def;
    if (n) {
      if (auto f = n->value<double>(); f && (n->is_floating_point() || n->is_integer()))
        v = *f;
      else
        fail(n, k, std::string("expected a number, found ") + type_name(*n));
      if (!std::isfinite(v)) fail(n, k, "must be finite");
    }
    if (ok && !ok(v)) fail(n, k, std::string("must be ") + rule + " (is " + fmt(v) + ")");
    return v;
  }
  int integer(const std::string& k, int def, int lo, int hi) {
    const toml::node* n = node(k);
    long long v = def;
    if (n) {
      if (!n->is_integer()) fail(n, k, std::string("expected an integer, found ") + type_name(*n));
      v = *n->value<long long>();
    }
    if (v < lo || v > hi) fail(n, k, "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  bool boolean(const std::string& k, bool def) {
    const toml::node* n = node(k);
    if (!n) return def;
    if (!n->is_boolean()) fail(n, k, std::string("expected true or false, found ") + type_name(*n));
    return *n->value<bool>();
  }
  std::string text(const std::string& k, const std::string& def, const std::vector<std::string>& allowed = {}) {
    const toml::node* n = node(k);
    std::string v = def;
    if (n) {
      if (!n->is_string()) fail(n, k, std::string("expected a string, found ") + type_name(*n));
      v = *n->value<std::string>();
    }
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string all;
      for (const auto& a : allowed) all += (all.empty() ? "" : ", ") + a;
      fail(n, k, "must be one of " + all + " (is '" + v + "')" + suggestion(v, allowed));
    }
    return v;
  }
  // An array of 2 (z = 0) or 3 finite numbers, each of magnitude at most `bound`.
  physics::Vec3 vec(const std::string& k, physics::Vec3 def, bool allow2 = true, double bound = 1e6,
                    const char* unit = "m") {
    const toml::node* n = node(k);
    if (!n) return def;
    const toml::array* a = n->as_array();
    if (!a || !(a->size() == 3 || (allow2 && a->size() == 2)))
      fail(n, k, allow2 ? "expected an array of 2 or 3 numbers" : "expected an array of 3 numbers");
    double c[3] = {0, 0, 0};
    for (std::size_t i = 0; i < a->size(); ++i) {
      auto f = (*a)[i].value<double>();
      if (!f || !((*a)[i].is_floating_point() || (*a)[i].is_integer())) fail(n, k, "array entries must be numbers");
      c[i] = *f;
      if (!std::isfinite(c[i])) fail(n, k, "entry " + std::to_string(i) + " must be finite (is " + fmt(c[i]) + ")");
      if (std::abs(c[i]) > bound)
        fail(
            n, k,
            "entry " + std::to_string(i) + " must lie within +-" + fmt(bound) + " " + unit + " (is " + fmt(c[i]) + ")");
    }
    return {c[0], c[1], c[2]};
  }
  const toml::table* sub(const std::string& k) {
    const toml::node* n = node(k);
    if (!n) return nullptr;
    if (!n->is_table()) fail(n, k, "expected a table");
    return n->as_table();
  }
  // Every key present must have been asked for.
  void finish() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      const std::string key(k.str());
      if (std::find(known_.begin(), known_.end(), key) == known_.end())
        throw SceneError(where(&v, file_) + ": unknown key '" + key_path(key) + "'" + suggestion(key, known_));
    }
  }

 private:
  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
  static const char* type_name(const toml::node& n) {
    switch (n.type()) {
      case toml::node_type::string:
        return "a string";
      case toml::node_type::integer:
        return "an integer";
      case toml::node_type::floating_point:
        return "a number";
      case toml::node_type::boolean:
        return "a boolean";
      case toml::node_type::array:
        return "an array";
      case toml::node_type::table:
        return "a table";
      default:
        return "a date or time";
    }
  }
  const toml::table* t_;
  std::string path_, file_;
  std::vector<std::string> known_;
};

const auto positive = [](double v) { return v > 0; };
const auto coord = [](double v) { return std::abs(v) <= 1e6; };  // plan coordinates, m
const auto zr = [](double v) { return std::abs(v) <= 1e4; };     // heights, m
const auto speed = [](double v) { return v >= 0 && v <= 50; };   // m/s
const auto angle = [](double v) { return std::abs(v) <= 360; };  // degrees
const auto nonneg = [](double v) { return v >= 0; };

toml::table parse_file(const fs::path& p, int depth) {
  if (depth > 8) throw SceneError(p.string() + ": 'extends' chain deeper than 8 files (a cycle?)");
  std::error_code ec;
  if (!fs::exists(p, ec)) throw SceneError(p.string() + ": no such scene file");
  if (fs::is_directory(p, ec)) throw SceneError(p.string() + ": is a folder, not a scene file");
  if (!fs::is_regular_file(p, ec))
    throw SceneError(p.string() + ": not a regular file (a device, FIFO or socket); give a scene file (TOML)");
  if (fs::file_size(p, ec) == 0) throw SceneError(p.string() + ": the scene file is empty");
  toml::table t;
  try {
    t = toml::parse_file(p.string());
  } catch (const toml::parse_error& e) {
    const auto& s = e.source();
    throw SceneError(p.string() + ":" + std::to_string(s.begin.line) + ":" + std::to_string(s.begin.column) +
                     ": TOML syntax error: " + std::string(e.description()));
  }
  if (t.empty())
    throw SceneError(p.string() + ": the scene file holds no keys (only comments or blank lines); see docs/scenes.md");
  if (const toml::node* ext = t.get("extends")) {
    if (!ext->is_string()) throw SceneError(where(ext, p.string()) + ": key 'extends': expected a file name");
    fs::path base = fs::path(*ext->value<std::string>());
    if (base.is_relative()) base = p.parent_path() / base;
    if (std::error_code e2; !fs::exists(base, e2))
      throw SceneError(where(ext, p.string()) + ": key 'extends': " + base.string() + ": no such scene file");
    if (std::error_code e2; !fs::is_regular_file(base, e2))
      throw SceneError(where(ext, p.string()) + ": key 'extends': " + base.string() + ": not a scene file");
    toml::table merged = parse_file(base, depth + 1);
    std::function<void(toml::table&, const toml::table&)> merge = [&](toml::table& dst, const toml::table& src) {
      for (const auto& [k, v] : src) {
        if (v.is_table() && dst.get(k) && dst.get(k)->is_table())
          merge(*dst.get(k)->as_table(), *v.as_table());
        else
          dst.insert_or_assign(k, v);
      }
    };
    t.erase("extends");
    merge(merged, t);
    return merged;
  }
  return t;
}

void apply_override(toml::table& t, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw SceneError("--set " + kv + ": expected key=value, e.g. --set sheet.thickness=0.4");
  const std::string key = kv.substr(0, eq), val = kv.substr(eq + 1);
  if (key == "extends")
    throw SceneError("--set " + kv +
                     ": 'extends' cannot be set from the command line (it is read with the file); "
                     "name the base scene in the file, or run the base scene with --set");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + val);
  } catch (const toml::parse_error&) {
    parsed = toml::parse("v = \"" + val + "\"");  // a bare word is a string
  }
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  // Walk tables by name and arrays of tables by index: --set legs.1.diameter=3.0
  toml::node* cur = &t;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (toml::table* tb = cur->as_table()) {
      if (!tb->get(parts[i])) tb->insert(parts[i], toml::table{});
      cur = tb->get(parts[i]);
    } else if (toml::array* ar = cur->as_array()) {
      char* end = nullptr;
      const long idx = std::strtol(parts[i].c_str(), &end, 10);
      if (parts[i].empty() || *end || idx < 0 || static_cast<std::size_t>(idx) >= ar->size())
        throw SceneError("--set " + kv + ": '" + parts[i] + "' is not an index of " + parts[i - 1] +
                         (ar->empty() ? std::string(" (it has no entries)")
                                      : " (" +
                                            (ar->size() == 1 ? std::string("0, its only entry")
                                                             : "0.." + std::to_string(ar->size() - 1)) +
                                            ")"));
      cur = &(*ar)[static_cast<std::size_t>(idx)];
    } else {
      throw SceneError("--set " + kv + ": '" + parts[i] + "' is not a table");
    }
  }
  toml::table* tb = cur->as_table();
  if (!tb)
    throw SceneError("--set " + kv + ": '" + (parts.size() > 1 ? parts[parts.size() - 2] : key) +
                     "' is an array; name an entry, e.g. legs.0.x");
  tb->insert_or_assign(parts.back(), *parsed.get("v"));
}

LegSpec read_leg(const toml::table* lt, const std::string& path, const std::string& file, int index) {
  Section s(lt, path, file);
  LegSpec leg;
  leg.name = s.text("name", "leg" + std::to_string(index + 1));
  if (const std::string why = io::check_folder_name(leg.name); !why.empty())
    s.fail(s.node("name"), "name",
           "a leg's name names its loads.csv columns and a run folder: " + why.substr(0, why.find(" (")));
  const std::string type = s.text("type", "cylinder", {"cylinder", "cone", "truss"});
  leg.x = s.num("x", 0.0, coord, "within +-1e6 m");
  leg.y = s.num("y", 0.0, coord, "within +-1e6 m");
  leg.orientation_deg = s.num(
      "orientation_deg", 0.0, [](double v) { return std::abs(v) <= 360; }, "within +-360 degrees");
  if (type == "cylinder") {
    leg.type = LegSpec::Type::kCylinder;
    leg.cylinder.diameter = s.num(
        "diameter", 4.0, [](double v) { return v > 0 && v <= 1e3; }, "in (0, 1000] m");
    leg.cylinder.z_bottom = s.num("z_bottom", -12.0, zr, "within +-1e4 m");
    leg.cylinder.z_top = s.num(
        "z_top", 8.0, [&](double v) { return v > leg.cylinder.z_bottom && v <= 1e4; },
        "above z_bottom and at most 1e4 m");
  } else if (type == "cone") {
    leg.type = LegSpec::Type::kCone;
    auto& c = leg.cone;
    c.waterline_diameter = s.num(
        "waterline_diameter", 2.85, [](double v) { return v > 0 && v <= 1e3; }, "in (0, 1000] m");
    c.slope_deg = s.num(
        "slope_deg", 65.0, [](double v) { return v > 0 && v < 90; }, "between 0 and 90 degrees");
    c.top_diameter = s.num(
        "top_diameter", 1.6, [&](double v) { return v > 0 && v < c.waterline_diameter; },
        "positive and below waterline_diameter");
    c.bottom_diameter = s.num(
        "bottom_diameter", 4.0, [&](double v) { return v > c.waterline_diameter && v <= 1e3; },
        "above waterline_diameter (an upward-breaking cone widens downwards) and at most 1000 m");
    c.z_waterline = s.num("z_waterline", 0.0, zr, "within +-1e4 m");
    c.z_bottom = s.num("z_bottom", -8.0, zr, "within +-1e4 m");
    c.z_top = s.num("z_top", 8.0, zr, "within +-1e4 m");
  } else {
    leg.type = LegSpec::Type::kTruss;
    auto& t = leg.truss;
    t.chord_spacing = s.num(
        "chord_spacing", 12.0, [](double v) { return v > 0 && v <= 1e3; }, "in (0, 1000] m");
    t.chord_diameter = s.num(
        "chord_diameter", 0.9, [&](double v) { return v > 0 && v < t.chord_spacing; },
        "positive and below chord_spacing");
    t.brace_diameter = s.num(
        "brace_diameter", 0.4, [](double v) { return v > 0 && v <= 100; }, "in (0, 100] m");
    t.bay_height = s.num(
        "bay_height", 4.0, [](double v) { return v >= 0.01 && v <= 1e3; }, "in [0.01, 1000] m");
    t.z_bottom = s.num("z_bottom", -12.0, zr, "within +-1e4 m");
    t.z_top = s.num(
        "z_top", 8.0, [&](double v) { return v > t.z_bottom && v <= 1e4; }, "above z_bottom and at most 1e4 m");
    // The generator makes members bay by bay: at most 10,000 bays a leg.
    if ((t.z_top - t.z_bottom) / t.bay_height > 1e4)
      s.fail(s.node("bay_height"), "bay_height", "gives more than 10,000 bays between z_bottom and z_top");
  }
  if (const toml::table* ct = s.sub("compliant")) {
    Section c(ct, path + ".compliant", file);
    leg.compliant.enabled = c.boolean("enabled", true);
    leg.compliant.mass = c.num("mass", 1.0e5, positive, "positive");
    leg.compliant.stiffness = c.num("stiffness", 2.0e7, positive, "positive");
    leg.compliant.damping_ratio = c.num("damping_ratio", 0.05, nonneg, "non-negative");
    leg.compliant.direction = c.vec("direction", {1, 0, 0}, true, 1e6, "");
    if (physics::norm(leg.compliant.direction) == 0) c.fail(ct, "direction", "must not be zero");
    c.finish();
  }
  s.finish();
  try {
    (void)leg_members(leg, 0);
  } catch (const std::invalid_argument& e) {
    throw SceneError(where(lt, file) + ": " + path + " (" + leg.name + "): " + e.what());
  }
  return leg;
}

}  // namespace

// Why a leg stands outside the ice's path for a drift at `direction_deg` ("" when inside): the
// path is the band the sheet sweeps as it drifts (its corners, turned by the sheet's
// orientation about its origin, projected across the drift), downstream of its upstream-most
// corner.
static std::string outside_path(const SheetSpec& sp, const LegSpec& leg, double direction_deg) {
  const double drift = direction_deg * M_PI / 180.0;
  const physics::Vec3 along{std::cos(drift), std::sin(drift), 0}, across{-along.y, along.x, 0};
  double across_lo = 1e300, across_hi = -1e300, along_lo = 1e300;
  for (const physics::Vec3& c : sheet_corners(sp)) {
    across_lo = std::min(across_lo, physics::dot(c - sp.origin, across));
    across_hi = std::max(across_hi, physics::dot(c - sp.origin, across));
    along_lo = std::min(along_lo, physics::dot(c - sp.origin, along));
  }
  const physics::Vec3 at{leg.x - sp.origin.x, leg.y - sp.origin.y, 0};
  const double leg_across = physics::dot(at, across), leg_along = physics::dot(at, along);
  if (leg_across >= across_lo && leg_across <= across_hi && leg_along >= along_lo) return "";
  char band[240];
  std::snprintf(band, sizeof band,
                "the sheet spans %.3f .. %.3f m across its drift at %.1f deg and starts %.3f m along it, from its "
                "corner (%.3f, %.3f); the leg is %.3f m across and %.3f m along",
                across_lo, across_hi, direction_deg, along_lo, sp.origin.x, sp.origin.y, leg_across, leg_along);
  return band;
}

SceneDesc load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table t = parse_file(fs::path(path), 0);
  for (const auto& o : overrides) apply_override(t, o);
  SceneDesc d;
  d.source = path;
  const std::string file = path;
  bool sheet_faces_drift = true;
  Section top(&t, "", file);
  const auto* sc = top.sub("scene");
  {
    Section s(sc, "scene", file);
    d.name = s.text("name", io::folder_name_from(fs::path(path).stem().string()));
    if (const std::string why = io::check_folder_name(d.name); !why.empty()) s.fail(s.node("name"), "name", why);
    s.finish();
  }
  {
    Section s(top.sub("ice"), "ice", file);
    auto& m = d.ice;
    m.density = s.num(
        "density", 920.0, [](double v) { return v > 100 && v < 2000; }, "between 100 and 2000 kg/m^3");
    m.youngs_modulus = s.num("youngs_modulus", 1.0e9, positive, "positive (Pa)");
    m.poisson = s.num(
        "poisson", 0.33, [](double v) { return v >= 0 && v < 0.5; }, "in [0, 0.5)");
    m.flexural_strength = s.num("flexural_strength", 0.85e6, positive, "positive (Pa)");
    m.compressive_strength = s.num("compressive_strength", 2.0e6, positive, "positive (Pa)");
    m.bond_radius_ratio = s.num(
        "bond_radius_ratio", 1.0, [](double v) { return v > 0 && v <= 1; }, "in (0, 1]");
    m.softening_ratio = s.num(
        "softening_ratio", 1.5, [](double v) { return v > 1; }, "above 1");
    m.restitution = s.num(
        "restitution", 0.5, [](double v) { return v > 0 && v <= 1; }, "in (0, 1]");
    m.friction = s.num("friction", 0.3, nonneg, "non-negative");
    m.bond_damping_ratio = s.num(
        "bond_damping_ratio", 0.05, [](double v) { return v >= 0 && v <= 1; }, "in [0, 1]");
    m.tensile_factor = s.num("tensile_factor", 1.0, positive, "positive");
    m.shear_factor = s.num("shear_factor", 0.5, positive, "positive");
    m.compressive_factor = s.num("compressive_factor", 1.0, positive, "positive");
    m.crushing_factor = s.num("crushing_factor", 1.0, nonneg, "non-negative (0: no crushing limit)");
    s.finish();
  }
  {
    Section s(top.sub("sheet"), "sheet", file);
    auto& sp = d.sheet.spec;
    sp.length = s.num("length", 20.0, positive, "positive (m)");
    sp.width = s.num("width", 15.0, positive, "positive (m)");
    sp.thickness = s.num("thickness", 0.5, positive, "positive (m)");
    sp.diameter = s.num(
        "particle_diameter", 0.25, [&](double v) { return v > 0 && v <= sp.thickness; },
        "positive and not larger than the ice thickness");
    if (sp.length < 2 * sp.diameter || sp.width < 2 * sp.diameter)
      s.fail(s.node("length"), "length", "the sheet must be at least two particles long and wide");
    sp.origin.x = s.num("x", 0.0, coord, "within +-1e6 m");
    sp.origin.y = s.num("y", -0.5 * sp.width, coord, "within +-1e6 m");
    // Absent: the drift direction (drive.direction_deg), set once [drive] is read.
    sheet_faces_drift = s.node("orientation_deg") == nullptr;
    sp.orientation_deg = s.num(
        "orientation_deg", 0.0, [](double v) { return std::abs(v) <= 360; }, "within +-360 degrees");
    sp.offset_along = s.num(
        "offset_along", 0.0, [&](double v) { return v > -sp.diameter && v <= 0; },
        "in (-particle_diameter, 0] (m): at most one period of the packing, upstream");
    sp.offset_across = s.num(
        "offset_across", 0.0, [&](double v) { return std::abs(v) <= 0.5 * std::sqrt(3.0) * sp.diameter; },
        "within +-sqrt(3)/2 particle_diameter (m): one period of the packing (two rows) across the sheet");
    d.sheet.initial_velocity = s.vec("initial_velocity", {0, 0, 0}, true, 50.0, "m/s");
    if (const toml::table* ft = s.sub("floes")) {
      Section f(ft, "sheet.floes", file);
      auto& fl = d.sheet.floes;
      fl.enabled = f.boolean("enabled", true);
      fl.mean_diameter = f.num(
          "mean_diameter", 5.0, [&](double v) { return v >= 4 * sp.diameter && v <= 1e4; },
          "at least 4 particle diameters and at most 1e4 m");
      fl.concentration = f.num(
          "concentration", 0.8, [](double v) { return v > 0 && v <= 1; }, "in (0, 1]");
      fl.irregularity = f.num(
          "irregularity", 0.4, [](double v) { return v >= 0 && v <= 0.5; }, "in [0, 0.5]");
      fl.thickness_min = f.num(
          "thickness_min", sp.thickness, [&](double v) { return v > 0 && v <= sp.thickness; },
          "positive and at most sheet.thickness (m)");
      fl.thickness_max = f.num(
          "thickness_max", sp.thickness, [&](double v) { return v >= fl.thickness_min && v <= sp.thickness; },
          "between thickness_min and sheet.thickness (m)");
      fl.from = f.num(
          "from", 0.0, [&](double v) { return v >= 0 && v < sp.length; }, "in [0, sheet.length) (m)");
      fl.to = f.num(
          "to", sp.length, [&](double v) { return v > fl.from + 2 * sp.diameter && v <= sp.length; },
          "above from + 2 particle diameters and at most sheet.length (m)");
      fl.channel_width = f.num(
          "channel_width", sp.width, [&](double v) { return v >= 2 * sp.diameter && v <= sp.width; },
          "at least 2 particle diameters and at most sheet.width (m)");
      fl.seed = static_cast<std::uint64_t>(f.integer("seed", 1, 0, 2147483647));
      f.finish();
    }
    s.finish();
  }
  if (const toml::table* rt = top.sub("ridge")) {
    Section s(rt, "ridge", file);
    auto& r = d.ridge.spec;
    const auto& sp = d.sheet.spec;
    r.enabled = s.boolean("enabled", true);
    r.distance = s.num(
        "distance", 0.5 * sp.length, [&](double v) { return v > 0 && v < sp.length; },
        "inside the sheet: 0 < distance < sheet.length (m)");
    r.angle_deg = s.num(
        "angle_deg", 0.0, [](double v) { return std::abs(v) < 60; }, "within +-60 degrees");
    r.consolidated_thickness = s.num(
        "consolidated_thickness", sp.thickness, [&](double v) { return v >= sp.thickness && v <= 20; },
        "at least sheet.thickness and at most 20 m");
    r.keel_depth = s.num(
        "keel_depth", 4.0, [&](double v) { return v > sp.thickness && v <= 50; },
        "deeper than sheet.thickness and at most 50 m");
    r.keel_slope_deg = s.num(
        "keel_slope_deg", 30.0, [](double v) { return v > 5 && v <= 90; }, "in (5, 90] degrees");
    r.keel_bottom_width = s.num(
        "keel_bottom_width", 2.0, [](double v) { return v >= 0 && v <= 1000; }, "in [0, 1000] m");
    r.sail_height = s.num(
        "sail_height", 0.0, [](double v) { return v >= 0 && v <= 20; }, "in [0, 20] m");
    r.sail_slope_deg = s.num(
        "sail_slope_deg", 25.0, [](double v) { return v > 5 && v <= 90; }, "in (5, 90] degrees");
    r.porosity = s.num(
        "porosity", 0.3, [](double v) { return v > 0 && v < 1; }, "in (0, 1)");
    r.block_size = s.num(
        "block_size", sp.thickness, [&](double v) { return v >= 2 * sp.diameter && v <= 20; },
        "at least two particle diameters and at most 20 m");
    r.block_tilt_deg = s.num(
        "block_tilt_deg", 0.0, [](double v) { return v >= 0 && v <= 45; }, "in [0, 45] degrees");
    r.random_block_lattice = s.text("block_lattice", "aligned", {"aligned", "random"}) == "random";
    if (r.random_block_lattice && r.block_tilt_deg > 0)
      s.fail(s.node("block_tilt_deg"), "block_tilt_deg",
             "has no use with block_lattice = \"random\" (each block's lattice is turned at random already)");
    r.freeze_bond_strength = s.num(
        "freeze_bond_strength", 0.0, [](double v) { return v >= 0 && v <= 1; },
        "in [0, 1]: the freeze bonds' strengths over the ice's (0: no freeze bonds)");
    r.freeze_gap = s.num(
        "freeze_gap", 0.02, [&](double v) { return v >= 0 && v <= 0.5 * sp.diameter; },
        "in [0, half a particle diameter] (m)");
    {
      const std::string when = s.text("freeze", "as_built", {"as_built", "settled"});
      r.freeze_settled = when == "settled";
    }
    r.freeze_time = s.num(
        "freeze_time", 2.0, [](double v) { return v > 0 && v <= 1e4; }, "in (0, 1e4] s");
    r.seed = static_cast<std::uint64_t>(s.integer("seed", 1, 0, 2147483647));
    d.ridge.keel_cohesion = s.num(
        "keel_cohesion", 0.0, [](double v) { return v >= 0 && v <= 1e6; }, "in [0, 1e6] Pa");
    d.ridge.keel_friction_angle_deg = s.num(
        "keel_friction_angle_deg", 35.0, [](double v) { return v > 0 && v < 90; }, "in (0, 90) degrees");
    if (r.enabled && d.sheet.floes.enabled)
      s.fail(s.node("enabled"), "enabled", "a ridge and [sheet.floes] cannot be combined in one scene");
    s.finish();
  }
  {
    Section s(top.sub("water"), "water", file);
    auto& w = d.water;
    w.enabled = s.boolean("enabled", true);
    w.level = s.num("level", 0.0, zr, "within +-1e4 m");
    w.density = s.num(
        "density", 1025.0, [](double v) { return v > 500 && v < 2000; }, "between 500 and 2000 kg/m^3");
    if (w.enabled && d.ice.density >= w.density)
      s.fail(s.node("density"), "density", "must exceed the ice density, or the ice sinks");
    w.drag_cd = s.num("drag_coefficient", 0.005, nonneg, "non-negative");
    w.current = s.vec("current", {0, 0, 0}, true, 20.0, "m/s");
    w.model = s.text("buoyancy", "plate", {"plate", "sphere"}) == "plate" ? physics::kBuoyancyPlate
                                                                          : physics::kBuoyancySphere;
    w.heave_damping = s.num("heave_damping", 3.0, nonneg, "non-negative (1/s)");
    w.roll_damping = s.num("roll_damping", 3.0, nonneg, "non-negative (1/s)");
    s.finish();
  }
  {
    Section s(top.sub("drive"), "drive", file);
    d.drive.speed = s.num("speed", 0.0, speed, "in [0, 50] m/s");
    d.drive.direction_deg = s.num("direction_deg", 0.0, angle, "within +-360 degrees");
    d.drive.band = s.num(
        "band", 0.0, [&](double v) { return v >= 0 && v < d.sheet.spec.length; },
        "non-negative and shorter than the sheet");
    d.drive.ramp = s.num("ramp", 1.0, nonneg, "non-negative (s)");
    s.finish();
    if (sheet_faces_drift) d.sheet.spec.orientation_deg = d.drive.direction_deg;
  }
  {
    Section s(top.sub("boundaries"), "boundaries", file);
    d.boundaries.edge_band = s.num(
        "edge_band", 0.0, [&](double v) { return v >= 0 && 2 * v < d.sheet.spec.width; },
        "non-negative and below half the sheet width");
    d.boundaries.edge_stiffness = s.num("edge_stiffness", 0.0, nonneg, "non-negative (N/m)");
    d.boundaries.edge_damping_ratio = s.num("edge_damping_ratio", 1.0, nonneg, "non-negative");
    s.finish();
  }
  {
    Section s(top.sub("iso19906"), "iso19906", file);
    d.iso19906.edition =
        s.text("edition", "2019", {"2010", "2019"}) == "2010" ? iso::Edition::k2010 : iso::Edition::k2019;
    d.iso19906.rubble_height = s.num(
        "rubble_height", 0.0, [](double v) { return v >= 0 && v <= 50; }, "in [0, 50] m");
    s.finish();
  }
  {
    Section s(top.sub("structure"), "structure", file);
    d.structure.reference = s.vec("reference", {0, 0, -30}, false);
    d.structure.friction = s.num("friction", 0.1, nonneg, "non-negative");
    d.structure.search_margin = s.num(
        "search_margin", 0.5, [](double v) { return v >= 0 && v <= 100; }, "in [0, 100] m");
    s.finish();
  }
  std::vector<const toml::table*> leg_tables;  // for the path check, once the timeline is read
  if (const toml::node* legs = top.node("legs")) {
    const toml::array* a = legs->as_array();
    if (!a) top.fail(legs, "legs", "expected an array of tables ([[legs]])");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* lt = (*a)[i].as_table();
      if (!lt) top.fail(&(*a)[i], "legs", "every entry must be a table");
      const LegSpec leg = read_leg(lt, "legs[" + std::to_string(i) + "]", file, static_cast<int>(i));
      leg_tables.push_back(lt);
      for (const auto& other : d.structure.legs)
        if (other.name == leg.name)
          throw SceneError(where(lt, file) + ": key 'legs[" + std::to_string(i) + "].name': '" + leg.name +
                           "' names another leg too; every leg needs its own name (loads.csv columns, --only-leg)");
      try {
        add_leg(d.structure, leg);
      } catch (const std::invalid_argument& e) {
        throw SceneError(where(lt, file) + ": legs[" + std::to_string(i) + "]: " + e.what());
      }
    }
  }
  if (const toml::node* tl = top.node("timeline")) {
    const toml::array* a = tl->as_array();
    if (!a) top.fail(tl, "timeline", "expected an array of tables ([[timeline]])");
    double last = -1;
    for (std::size_t i = 0; i < a->size(); ++i) {
      Section s((*a)[i].as_table(), "timeline[" + std::to_string(i) + "]", file);
      if (!(*a)[i].is_table()) top.fail(&(*a)[i], "timeline", "every entry must be a table");
      TimelineEvent e;
      e.time = s.num(
          "time", 0.0, [&](double v) { return v >= 0 && v >= last; }, "non-negative and in order");
      last = e.time;
      e.set_drive = s.node("drive_speed") != nullptr || s.node("drive_direction_deg") != nullptr;
      e.drive_speed = s.num("drive_speed", d.drive.speed, speed, "in [0, 50] m/s");
      e.drive_direction_deg = s.num("drive_direction_deg", d.drive.direction_deg, angle, "within +-360 degrees");
      e.set_current = s.node("current") != nullptr;
      e.current = s.vec("current", d.water.current, true, 20.0, "m/s");
      s.finish();
      d.timeline.push_back(e);
    }
  }
  // Every leg must stand in the ice's path at one of the scene's drift directions at least
  // (the drive's, or one a timeline event turns it to).
  for (std::size_t i = 0; i < leg_tables.size(); ++i) {
    const LegSpec& leg = d.structure.legs[i];
    std::string why = outside_path(d.sheet.spec, leg, d.drive.direction_deg);
    for (const auto& e : d.timeline)
      if (!why.empty() && e.set_drive && outside_path(d.sheet.spec, leg, e.drive_direction_deg).empty()) why.clear();
    if (!why.empty())
      throw SceneError(where(leg_tables[i], file) + ": legs[" + std::to_string(i) + "] (" + leg.name + ") at (" +
                       std::to_string(leg.x) + ", " + std::to_string(leg.y) + ") lies outside the ice's path (" + why +
                       ")");
  }
  {
    Section s(top.sub("time"), "time", file);
    d.time.duration = s.num(
        "duration", 10.0, [](double v) { return v > 0 && v <= 1e7; }, "> 0 and at most 1e7 s");
    d.time.dt = s.num("dt", 0.0, nonneg, "non-negative (s; 0 for the stable step)");
    d.numerics.dt_safety = s.num(
        "dt_safety", 0.2, [](double v) { return v > 0 && v <= 0.5; }, "in (0, 0.5]");
    d.numerics.dt = d.time.dt;
    d.time.lead = s.num(
        "lead", 0.0, [](double v) { return v >= 0 && v <= 1e7; }, "in [0, 1e7] s");
    s.finish();
  }
  {
    Section s(top.sub("numerics"), "numerics", file);
    d.numerics.skin_fraction = s.num(
        "skin_fraction", NumericsSettings{}.skin_fraction, [](double v) { return v > 0 && v <= 1; }, "in (0, 1]");
    d.numerics.max_neighbors = s.integer("max_neighbors", NumericsSettings{}.max_neighbors, 12, 64);
    d.numerics.gravity = s.vec("gravity", {0, 0, -9.81}, false, 100.0, "m/s^2");
    d.numerics.grid_margin = s.num(
        "grid_margin", 5.0, [](double v) { return v > 0 && v <= 1e3; }, "in (0, 1000] m");
    d.numerics.grid_margin_z = s.num(
        "grid_margin_z", 2.0, [](double v) { return v > 0 && v <= 1e3; }, "in (0, 1000] m");
    d.numerics.damp_lin = s.num("linear_damping", 0.0, nonneg, "non-negative (1/s)");
    d.numerics.damp_rot = s.num("rotational_damping", 0.0, nonneg, "non-negative (1/s)");
    const std::string shares = s.text("bond_shares", physics::bond_shares_name(NumericsSettings{}.bond_shares),
                                      {"auto", "gathered", "recomputed"});
    physics::bond_shares_from_name(shares.c_str(), d.numerics.bond_shares);  // one of the three: checked above
    d.numerics.particle_lanes = s.integer("particle_lanes", 0, 0, physics::kMaxParticleLanes);
    if (!physics::particle_lanes_valid(d.numerics.particle_lanes))
      s.fail(s.node("particle_lanes"), "particle_lanes",
             "must be 0 (auto) or a power of two up to " + std::to_string(physics::kMaxParticleLanes) + " (is " +
                 std::to_string(d.numerics.particle_lanes) + ")");
    d.numerics.fused_kick = s.boolean("fused_kick", NumericsSettings{}.fused_kick);
    d.numerics.drive_ramp = d.drive.ramp;
    s.finish();
  }
  {
    Section s(top.sub("output"), "output", file);
    d.output.load_interval = s.num("load_interval", 0.01, positive, "positive (s)");
    d.output.snapshot_interval = s.num("snapshot_interval", 0.0, nonneg, "non-negative (s)");
    d.output.checkpoint_interval = s.num("checkpoint_interval", 0.0, nonneg, "non-negative (s)");
    d.output.checkpoint_wall_interval =
        s.num("checkpoint_wall_interval", 600.0, nonneg, "non-negative (s of wall time; 0: none)");
    d.output.progress_interval = s.num("progress_interval", 2.0, positive, "positive (s)");
    d.output.jam_interval = s.num("jam_interval", 0.1, nonneg, "non-negative (s)");
    s.finish();
  }
  {
    Section s(top.sub("render"), "render", file);
    auto& r = d.render;
    r.enabled = s.boolean("enabled", false);
    r.width = s.integer("width", 1280, 16, 7680);
    r.height = s.integer("height", 720, 16, 4320);
    if (r.width % 2 || r.height % 2) s.fail(s.node("width"), "width", "width and height must be even (H.264, yuv420p)");
    r.fps = s.num(
        "fps", 30.0, [](double v) { return v > 0 && v <= 240; }, "in (0, 240]");
    r.camera = s.text("camera", "oblique", {"top", "oblique", "side", "leg", "rear_legs", "follow", "path"});
    r.layout = s.text("layout", "single", {"single", "quad"});
    if (const toml::node* kn = s.node("keyframes")) {
      const toml::array* a = kn->as_array();
      if (!a) s.fail(kn, "keyframes", "expected an array of tables ([[render.keyframes]])");
      double last = -1;
      for (std::size_t i = 0; i < a->size(); ++i) {
        if (!(*a)[i].is_table()) s.fail(&(*a)[i], "keyframes", "every entry must be a table");
        Section k((*a)[i].as_table(), "render.keyframes[" + std::to_string(i) + "]", file);
        CameraKey c;
        c.time = k.num(
            "time", 0.0, [&](double v) { return v >= 0 && v >= last; }, "non-negative and in order");
        last = c.time;
        c.eye = k.vec("eye", {0, 0, 0}, false);
        c.target = k.vec("target", {0, 0, 0}, false);
        if (physics::norm(c.eye - c.target) == 0) k.fail(k.node("eye"), "eye", "must differ from target");
        k.finish();
        r.keyframes.push_back(c);
      }
    }
    if (r.camera == "path" && r.keyframes.empty())
      s.fail(s.node("camera"), "camera", "\"path\" needs at least one [[render.keyframes]]");
    r.color = s.text("color", "bond_state", {"bond_state", "floe", "speed", "depth"});
    r.format = s.text("format", "mp4", {"mp4", "png"});
    r.crf = s.integer("crf", 20, 0, 51);
    r.samples = s.integer("samples", 4, 1, 32);
    r.depth_cues = s.boolean("depth_cues", true);
    r.spheres = s.text("spheres", "auto", {"auto", "compute", "raster"});
    s.finish();
  }
  top.node("extends");
  top.finish();
  return d;
}

std::string scene_to_toml(const SceneDesc& d) {
  auto vec3 = [](physics::Vec3 v) { return toml::array{v.x, v.y, v.z}; };
  toml::table t;
  t.insert("scene", toml::table{{"name", d.name}});
  const auto& m = d.ice;
  t.insert("ice", toml::table{{"density", m.density},
                              {"youngs_modulus", m.youngs_modulus},
                              {"poisson", m.poisson},
                              {"flexural_strength", m.flexural_strength},
                              {"compressive_strength", m.compressive_strength},
                              {"bond_radius_ratio", m.bond_radius_ratio},
                              {"softening_ratio", m.softening_ratio},
                              {"restitution", m.restitution},
                              {"friction", m.friction},
                              {"bond_damping_ratio", m.bond_damping_ratio},
                              {"tensile_factor", m.tensile_factor},
                              {"shear_factor", m.shear_factor},
                              {"compressive_factor", m.compressive_factor},
                              {"crushing_factor", m.crushing_factor}});
  const auto& sp = d.sheet.spec;
  t.insert("sheet", toml::table{{"length", sp.length},
                                {"width", sp.width},
                                {"thickness", sp.thickness},
                                {"particle_diameter", sp.diameter},
                                {"x", sp.origin.x},
                                {"y", sp.origin.y},
                                {"orientation_deg", sp.orientation_deg},
                                {"offset_along", sp.offset_along},
                                {"offset_across", sp.offset_across},
                                {"initial_velocity", vec3(d.sheet.initial_velocity)}});
  if (const auto& fl = d.sheet.floes; fl.enabled)
    t["sheet"].as_table()->insert("floes", toml::table{{"mean_diameter", fl.mean_diameter},
                                                       {"concentration", fl.concentration},
                                                       {"irregularity", fl.irregularity},
                                                       {"thickness_min", fl.thickness_min},
                                                       {"thickness_max", fl.thickness_max},
                                                       {"from", fl.from},
                                                       {"to", fl.to},
                                                       {"channel_width", fl.channel_width},
                                                       {"seed", static_cast<std::int64_t>(fl.seed)}});
  if (const auto& r = d.ridge.spec; r.enabled)
    t.insert("ridge", toml::table{{"distance", r.distance},
                                  {"angle_deg", r.angle_deg},
                                  {"consolidated_thickness", r.consolidated_thickness},
                                  {"keel_depth", r.keel_depth},
                                  {"keel_slope_deg", r.keel_slope_deg},
                                  {"keel_bottom_width", r.keel_bottom_width},
                                  {"sail_height", r.sail_height},
                                  {"sail_slope_deg", r.sail_slope_deg},
                                  {"porosity", r.porosity},
                                  {"block_size", r.block_size},
                                  {"block_tilt_deg", r.block_tilt_deg},
                                  {"block_lattice", r.random_block_lattice ? "random" : "aligned"},
                                  {"freeze_bond_strength", r.freeze_bond_strength},
                                  {"freeze_gap", r.freeze_gap},
                                  {"freeze", r.freeze_settled ? "settled" : "as_built"},
                                  {"freeze_time", r.freeze_time},
                                  {"seed", static_cast<std::int64_t>(r.seed)},
                                  {"keel_cohesion", d.ridge.keel_cohesion},
                                  {"keel_friction_angle_deg", d.ridge.keel_friction_angle_deg}});
  const auto& w = d.water;
  t.insert("water", toml::table{{"enabled", w.enabled},
                                {"level", w.level},
                                {"density", w.density},
                                {"drag_coefficient", w.drag_cd},
                                {"current", vec3(w.current)},
                                {"buoyancy", w.model == physics::kBuoyancyPlate ? "plate" : "sphere"},
                                {"heave_damping", w.heave_damping},
                                {"roll_damping", w.roll_damping}});
  t.insert("drive", toml::table{{"speed", d.drive.speed},
                                {"direction_deg", d.drive.direction_deg},
                                {"band", d.drive.band},
                                {"ramp", d.drive.ramp}});
  t.insert("boundaries", toml::table{{"edge_band", d.boundaries.edge_band},
                                     {"edge_stiffness", d.boundaries.edge_stiffness},
                                     {"edge_damping_ratio", d.boundaries.edge_damping_ratio}});
  t.insert("iso19906", toml::table{{"edition", d.iso19906.edition == iso::Edition::k2010 ? "2010" : "2019"},
                                   {"rubble_height", d.iso19906.rubble_height}});
  t.insert("structure", toml::table{{"reference", vec3(d.structure.reference)},
                                    {"friction", d.structure.friction},
                                    {"search_margin", d.structure.search_margin}});
  toml::array legs;
  for (const auto& l : d.structure.legs) {
    toml::table lt{{"name", l.name}, {"x", l.x}, {"y", l.y}, {"orientation_deg", l.orientation_deg}};
    switch (l.type) {
      case LegSpec::Type::kCylinder:
        lt.insert("type", "cylinder");
        lt.insert("diameter", l.cylinder.diameter);
        lt.insert("z_bottom", l.cylinder.z_bottom);
        lt.insert("z_top", l.cylinder.z_top);
        break;
      case LegSpec::Type::kCone:
        lt.insert("type", "cone");
        lt.insert("waterline_diameter", l.cone.waterline_diameter);
        lt.insert("slope_deg", l.cone.slope_deg);
        lt.insert("top_diameter", l.cone.top_diameter);
        lt.insert("bottom_diameter", l.cone.bottom_diameter);
        lt.insert("z_waterline", l.cone.z_waterline);
        lt.insert("z_bottom", l.cone.z_bottom);
        lt.insert("z_top", l.cone.z_top);
        break;
      case LegSpec::Type::kTruss:
        lt.insert("type", "truss");
        lt.insert("chord_spacing", l.truss.chord_spacing);
        lt.insert("chord_diameter", l.truss.chord_diameter);
        lt.insert("brace_diameter", l.truss.brace_diameter);
        lt.insert("bay_height", l.truss.bay_height);
        lt.insert("z_bottom", l.truss.z_bottom);
        lt.insert("z_top", l.truss.z_top);
        break;
    }
    if (l.compliant.enabled)
      lt.insert("compliant", toml::table{{"enabled", true},
                                         {"mass", l.compliant.mass},
                                         {"stiffness", l.compliant.stiffness},
                                         {"damping_ratio", l.compliant.damping_ratio},
                                         {"direction", vec3(l.compliant.direction)}});
    legs.push_back(std::move(lt));
  }
  if (!legs.empty()) t.insert("legs", std::move(legs));
  toml::array tl;
  for (const auto& e : d.timeline) {
    toml::table et{{"time", e.time}};
    if (e.set_drive) {
      et.insert("drive_speed", e.drive_speed);
      et.insert("drive_direction_deg", e.drive_direction_deg);
    }
    if (e.set_current) et.insert("current", vec3(e.current));
    tl.push_back(std::move(et));
  }
  if (!tl.empty()) t.insert("timeline", std::move(tl));
  t.insert("time", toml::table{{"duration", d.time.duration},
                               {"dt", d.time.dt},
                               {"dt_safety", d.numerics.dt_safety},
                               {"lead", d.time.lead}});
  t.insert("numerics", toml::table{{"skin_fraction", d.numerics.skin_fraction},
                                   {"max_neighbors", d.numerics.max_neighbors},
                                   {"gravity", vec3(d.numerics.gravity)},
                                   {"grid_margin", d.numerics.grid_margin},
                                   {"grid_margin_z", d.numerics.grid_margin_z},
                                   {"linear_damping", d.numerics.damp_lin},
                                   {"rotational_damping", d.numerics.damp_rot},
                                   {"bond_shares", physics::bond_shares_name(d.numerics.bond_shares)},
                                   {"particle_lanes", d.numerics.particle_lanes},
                                   {"fused_kick", d.numerics.fused_kick}});
  t.insert("output", toml::table{{"load_interval", d.output.load_interval},
                                 {"snapshot_interval", d.output.snapshot_interval},
                                 {"checkpoint_interval", d.output.checkpoint_interval},
                                 {"checkpoint_wall_interval", d.output.checkpoint_wall_interval},
                                 {"progress_interval", d.output.progress_interval},
                                 {"jam_interval", d.output.jam_interval}});
  const auto& r = d.render;
  toml::array keys;
  for (const auto& k : r.keyframes)
    keys.push_back(toml::table{{"time", k.time}, {"eye", vec3(k.eye)}, {"target", vec3(k.target)}});
  t.insert("render", toml::table{{"enabled", r.enabled},
                                 {"width", r.width},
                                 {"height", r.height},
                                 {"fps", r.fps},
                                 {"camera", r.camera},
                                 {"layout", r.layout},
                                 {"color", r.color},
                                 {"format", r.format},
                                 {"crf", r.crf},
                                 {"samples", r.samples},
                                 {"depth_cues", r.depth_cues},
                                 {"spheres", r.spheres}});
  if (!keys.empty()) t["render"].as_table()->insert("keyframes", std::move(keys));
  std::ostringstream o;
  o << "# Resolved scene: every key with the value used (defaults included).\n" << t << "\n";
  return o.str();
}

}  // namespace icedem::scene
