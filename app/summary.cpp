#include "app/summary.h"

#include "icedem_commit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "sim/core/iso19906.h"
#include "sim/io/jam_output.h"

namespace icedem::app {

using nlohmann::json;

namespace {

// ISO 19906 reference loads for a leg, for comparison with the DEM ([iso19906]: the crushing
// form's edition, the ride-up rubble height on sloping structures).
json iso_json(const scene::SceneDesc& d, const LegSpec& l) {
  const double h = d.sheet.spec.thickness;
  const iso::Edition ed = d.iso19906.edition;
  const char* form =
      ed == iso::Edition::k2019 ? "ISO 19906:2019 A.8.2.4.3.3 (with f_AR)" : "ISO 19906:2010 A.8.2.4.3.3";
  auto crush = [&](double w) {
    return json{{"temperate_CR_1.8MPa_N", iso::crushing(w, h, 1.8e6, ed)},
                {"sub_arctic_CR_2.4MPa_N", iso::crushing(w, h, 2.4e6, ed)},
                {"arctic_CR_2.8MPa_N", iso::crushing(w, h, 2.8e6, ed)}};
  };
  // A first-year ridge: the keel's passive failure plus the consolidated layer's crushing
  // (A.8.2.4.5), over the leg's width (a truss leg: its chords' outer width).
  auto ridge = [&](double w, json j) {
    if (!d.ridge.spec.enabled) return j;
    const RidgeSpec& r = d.ridge.spec;
    const double hc = r.consolidated_thickness > 0 ? r.consolidated_thickness : h;
    const double below = r.keel_depth - (d.ice.density / d.water.density) * h - (hc - h);  // below the layer
    const double fk = iso::ridge_keel(w, below, d.ridge.keel_cohesion, d.ridge.keel_friction_angle_deg, r.porosity,
                                      d.water.density, d.ice.density);
    json c{{"temperate_CR_1.8MPa_N", iso::crushing(w, hc, 1.8e6, ed)},
           {"sub_arctic_CR_2.4MPa_N", iso::crushing(w, hc, 2.4e6, ed)},
           {"arctic_CR_2.8MPa_N", iso::crushing(w, hc, 2.8e6, ed)}};
    j["ridge"] = {
        {"method", "first-year ridge, ISO 19906 A.8.2.4.5: keel passive failure (keel depth " + std::to_string(below) +
                       " m below the consolidated layer, c = " + std::to_string(d.ridge.keel_cohesion) +
                       " Pa, phi = " + std::to_string(d.ridge.keel_friction_angle_deg) +
                       " deg, eta = " + std::to_string(r.porosity) + ") plus crushing of the " + std::to_string(hc) +
                       " m consolidated layer, w = " + std::to_string(w) + " m"},
        {"keel_N", fk},
        {"consolidated_crushing", c},
        {"total_sub_arctic_CR_2.4MPa_N", fk + iso::crushing(w, hc, 2.4e6, ed)}};
    return j;
  };
  switch (l.type) {
    case LegSpec::Type::kCylinder:
      return ridge(l.cylinder.diameter, {{"method", std::string("crushing, ") + form + ", w = leg diameter"},
                                         {"crushing", crush(l.cylinder.diameter)}});
    case LegSpec::Type::kTruss:
      return ridge(l.truss.chord_spacing + l.truss.chord_diameter,
                   {{"method", std::string("crushing on one chord, ") + form + " (no shielding between chords)"},
                    {"crushing_per_chord", crush(l.truss.chord_diameter)}});
    case LegSpec::Type::kCone: {
      iso::SlopingInput in{};
      in.width = l.cone.waterline_diameter;
      in.thickness = h;
      in.slope_deg = l.cone.slope_deg;
      in.friction = d.structure.friction;
      in.flexural_strength = d.ice.flexural_strength;
      in.youngs_modulus = d.ice.youngs_modulus;
      in.poisson = d.ice.poisson;
      in.water_density = d.water.density;
      in.ice_density = d.ice.density;
      in.rubble_height = d.iso19906.rubble_height;
      in.porosity = 0.3;
      in.rubble_angle_deg = 40.0;
      in.rubble_friction_deg = 45.0;
      in.ice_ice_friction = d.ice.friction;
      const iso::CroasdaleTerms c = iso::croasdale(in);
      return ridge(l.cone.waterline_diameter,
                   {{"method", "Croasdale 2D+3D (ISO 19906 A.8.2.4.4) and Ralston, ride-up rubble h_r = " +
                                   std::to_string(in.rubble_height) + " m ([iso19906] rubble_height)"},
                    {"croasdale_N", c.total},
                    {"croasdale_breaking_N", c.breaking},
                    {"croasdale_turning_N", c.turning},
                    {"ralston_N", iso::ralston(in, l.cone.top_diameter)}});
    }
  }
  return {};
}

// A period that the record does not define (fewer than two peaks or events, no spectral
// peak) is null, never 0.
json period(double s) { return s > 0 && std::isfinite(s) ? json(s) : json(nullptr); }

json stats_json(const io::SeriesStats& s) {
  return {{"max", s.max},
          {"min", s.min},
          {"mean", s.mean},
          {"std", s.std},
          {"p95", s.p95},
          {"p99", s.p99},
          {"period_spectral_s", period(s.period_spectral)},
          {"breaking_events", s.events},
          {"period_events_s", period(s.period_events)},
          {"event_interval_q1_s", period(s.interval_q1)},
          {"event_interval_q3_s", period(s.interval_q3)},
          {"quiet_share", s.quiet_share}};
}

// Loads (per leg with the ISO 19906 reference, base shear, overturning moment) and, with jam
// counts, the jamming block, added to `summary`; returns the jamming line for the log.
}  // namespace

std::string add_load_summary(json& summary, const scene::SceneDesc& d, const io::LoadSummary& ls,
                             const std::vector<JamStats>* jams, double ji,
                             const std::vector<std::pair<double, double>>& zone, double particle_mass) {
  json legs = json::array();
  for (std::size_t k = 0; k < ls.legs.size(); ++k) {
    const auto& l = ls.legs[k];
    legs.push_back({{"name", l.name},
                    {"first_load_s", l.first_load_s >= 0 ? json(l.first_load_s) : json(nullptr)},
                    {"iso19906", iso_json(d, d.structure.legs[k])},
                    {"Fx_N", stats_json(l.fx)},
                    {"Fy_N", stats_json(l.fy)},
                    {"Fz_N", stats_json(l.fz)},
                    {"Mx_Nm", stats_json(l.mx)},
                    {"My_Nm", stats_json(l.my)},
                    {"Mz_Nm", stats_json(l.mz)},
                    {"F_horizontal_N", stats_json(l.horizontal)}});
  }
  summary["legs"] = legs;
  if (ls.legs.size() >= 2) {
    // The paper's shielding measure within the rig: each leg's max and mean Fx over those of
    // the front leg, the one the ice reached first (first contact; legs first loaded in the
    // same sample are reported as tied). Without any load, the one furthest upstream along
    // the drive direction.
    const io::FrontLeg fl = io::front_by_first_contact(ls.legs);
    std::size_t front = fl.leg >= 0 ? static_cast<std::size_t>(fl.leg) : 0;
    if (fl.leg < 0) {
      const double a = d.drive.direction_deg * M_PI / 180.0;
      for (std::size_t k = 1; k < d.structure.legs.size(); ++k) {
        const auto& l = d.structure.legs[k];
        const auto& f = d.structure.legs[front];
        if (l.x * std::cos(a) + l.y * std::sin(a) < f.x * std::cos(a) + f.y * std::sin(a)) front = k;
      }
    }
    json tied = json::array();
    for (int k : fl.tied) tied.push_back(ls.legs[k].name);
    json ratios = json::array();
    for (std::size_t k = 0; k < ls.legs.size(); ++k) {
      if (k == front) continue;
      const auto& f = ls.legs[front].fx;
      ratios.push_back({{"leg", ls.legs[k].name},
                        {"max_Fx_over_front", f.max != 0 ? json(ls.legs[k].fx.max / f.max) : json(nullptr)},
                        {"mean_Fx_over_front", f.mean != 0 ? json(ls.legs[k].fx.mean / f.mean) : json(nullptr)}});
    }
    summary["rear_over_front"] = {
        {"front", ls.legs[front].name},
        {"front_found_by", fl.leg >= 0 ? "first contact" : "upstream position (no leg was loaded)"},
        {"front_first_load_s", fl.leg >= 0 ? json(ls.legs[front].first_load_s) : json(nullptr)},
        {"front_tied_with", tied},
        {"legs", ratios}};
  }
  summary["base_shear_N"] = stats_json(ls.shear);
  summary["overturning_moment_Nm"] = stats_json(ls.moment);
  if (!jams) return "";
  const io::JamSummary js = io::summarise_jams(*jams, particle_mass, ji);
  json zone_json = json::array();
  for (const auto& [x, y] : zone) zone_json.push_back({x, y});
  json events = json::array();
  std::vector<io::JamEvent> ev = js.events;
  std::stable_sort(ev.begin(), ev.end(),
                   [](const auto& a, const auto& b) { return a.end - a.start > b.end - b.start; });
  for (std::size_t k = 0; k < ev.size() && k < 20; ++k)
    events.push_back({{"start_s", ev[k].start},
                      {"end_s", ev[k].end + ji},
                      {"max_floes", ev[k].max_floes},
                      {"max_mass_kg", ev[k].max_mass}});
  summary["jamming"] = {{"interval_s", ji},
                        {"zone_xy_m", zone_json},
                        {"samples", js.samples},
                        {"events", js.events.size()},
                        {"total_duration_s", js.total_duration},
                        {"longest_s", js.longest},
                        {"max_jam_mass_kg", js.max_jam_mass},
                        {"max_jam_floe_kg", js.max_floe_mass},
                        {"zone_ice_mass_kg", {{"max", js.zone_mass_max}, {"mean", js.zone_mass_mean}}},
                        {"zone_broken_ice_mass_kg", {{"max", js.zone_broken_max}, {"mean", js.zone_broken_mean}}},
                        {"longest_events", events}};
  std::ostringstream m;
  m << "jamming: " << js.events.size() << " events (floes on two legs or more), " << js.total_duration
    << " s in all, longest " << js.longest << " s, largest jam " << js.max_jam_mass / 1e3
    << " t; ice between the legs up to " << js.zone_mass_max / 1e3 << " t (broken " << js.zone_broken_max / 1e3
    << " t)";
  return m.str();
}

std::string period_text(double s) {
  if (!(s > 0) || !std::isfinite(s)) return "undefined";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g s", s);
  return b;
}

json summary_head(const scene::SceneDesc& d, const SummaryHead& h) {
  json s = {{"icedem", ICEDEM_VERSION},
            {"commit", ICEDEM_COMMIT},
            {"scene", h.scene_path},
            {"name", d.name},
            {"particles", h.particles},
            {"bonds", h.bonds},
            {"dt_s", h.dt},
            {"simulated_s", h.simulated_s},
            {"load_samples", h.load_samples},
            {"load_interval_s", h.load_interval_s},
            {"load_statistics",
             "max and min over every step; mean, std, breaking events and periods of the series of "
             "load-interval means"}};
  if (d.time.lead > 0) s["lead_s"] = d.time.lead;  // the rig's time = this run's + lead_s
  return s;
}

json floes_json(const io::FloeSummary& f, double at_s, double h, double speed) {
  json fj = {{"at_s", at_s},
             {"rule",
              "connected pieces of unbroken bonds, less the parent sheet (driven, fixed or edge-spring "
              "particles); pieces of plan area below h^2 are rubble"},
             {"min_particles", f.min_particles},
             {"floes", f.floes},
             {"rubble_pieces", f.rubble_pieces},
             {"rubble_particles", f.rubble_particles},
             {"parent_particles", f.parent_particles},
             {"along_mean_m", f.along_mean},
             {"along_median_m", f.along_median},
             {"along_mass_weighted_m", f.along_mass_weighted},
             {"across_mean_m", f.across_mean},
             {"area_mean_m2", f.area_mean},
             {"largest_mass_kg", f.largest_mass_kg},
             {"along_mean_over_h", f.along_mean / h}};
  if (speed > 0 && f.floes > 0) fj["implied_period_s"] = f.along_mean / speed;  // T = L / v
  return fj;
}

}  // namespace icedem::app
