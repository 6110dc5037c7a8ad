#include "app/study.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "sim/io/run_folder.h"

namespace icedem::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json read_json(const fs::path& f) {
  std::ifstream in(f);
  if (!in) return json(json::value_t::discarded);
  return json::parse(in, nullptr, false);
}

// The numbers under `j`, flattened to prefix_key_subkey (the ISO block of a leg's summary).
void flatten(const json& j, const std::string& prefix, std::vector<std::pair<std::string, double>>& out) {
  if (j.is_number()) {
    out.emplace_back(prefix, j.get<double>());
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten(v, prefix.empty() ? k : prefix + "_" + k, out);
  }
}

bool as_number(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && std::isfinite(v);
}

// A string inside single quotes in a gnuplot script ('' is a quote).
std::string gq(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

struct Stat {
  bool ok = false;
  double mean = 0, std = 0, lo = 0, hi = 0;
};

struct CaseResult {
  std::string status;  // ok, incomplete (k of n), missing
  int members = 0;
  std::map<std::string, Stat> q;
  std::map<std::string, double> iso;
};

// A chart: the quantities drawn (name, label), their unit scale, and the ISO references whose
// names start with `iso_prefix`.
struct Chart {
  std::string file, title, ylabel;
  double scale;
  std::vector<std::pair<std::string, std::string>> series;
  std::string iso_prefix;
};

}  // namespace

std::string shell_word(const std::string& w) {
  std::string q = "'";
  for (char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string csv_cell(const std::string& v) {
  if (v.find_first_of(",\"") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

bool changes_calibration(const std::string& key) {
  static const std::set<std::string> keys = {
      "sheet.particle_diameter", "sheet.thickness",          "ice.youngs_modulus",    "ice.poisson",
      "ice.flexural_strength",   "ice.compressive_strength", "ice.bond_radius_ratio", "ice.softening_ratio",
      "ice.bond_damping_ratio",  "ice.crushing_factor",      "ice.tensile_factor",    "ice.shear_factor",
      "ice.compressive_factor"};
  return keys.count(key) > 0;
}

bool factors_follow(const std::vector<std::string>& keys, const std::vector<bool>& linked) {
  int found = 0;
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (linked[k] &&
        (keys[k] == "ice.tensile_factor" || keys[k] == "ice.shear_factor" || keys[k] == "ice.compressive_factor"))
      ++found;
  return found == 3;
}

int write_study(const fs::path& out, const std::vector<std::string>& keys, const std::vector<bool>& linked,
                const std::vector<StudyCase>& cases, const std::vector<std::string>& legs,
                std::vector<std::string>& not_ok, std::vector<std::string>& notes) {
  std::vector<std::string> quantities;
  for (const auto& l : legs)
    for (const char* s : {"_Fx_max_N", "_Fx_p99_N", "_Fx_mean_N"}) quantities.push_back(l + s);
  for (const char* s : {"base_shear_max_N", "base_shear_p99_N", "base_shear_mean_N", "overturning_max_Nm",
                        "overturning_p99_Nm", "overturning_mean_Nm"})
    quantities.push_back(s);

  std::vector<CaseResult> results(cases.size());
  std::vector<std::string> iso_names;  // in first-seen order
  for (std::size_t c = 0; c < cases.size(); ++c) {
    CaseResult& r = results[c];
    const fs::path dir = cases[c].folder;
    const json e = read_json(dir / "ensemble.json");
    if (e.is_discarded() || !e.is_object()) {
      r.status = "missing";
      not_ok.push_back(dir.filename().string() + " (no ensemble.json)");
      continue;
    }
    r.members = e.value("members", 0);
    const std::size_t ok = e.contains("members_ok") ? e["members_ok"].size() : 0;
    r.status = ok == static_cast<std::size_t>(r.members) && ok > 0
                   ? "ok"
                   : "incomplete (" + std::to_string(ok) + " of " + std::to_string(r.members) + ")";
    if (r.status != "ok") not_ok.push_back(dir.filename().string() + " (" + r.status + ")");
    const json& qs = e.contains("quantities") ? e["quantities"] : json::object();
    for (const auto& name : quantities) {
      if (!qs.contains(name)) continue;
      const json& q = qs[name];
      Stat s;
      if (q.value("mean", json()).is_number() && q.contains("ci95_of_mean") && q["ci95_of_mean"].is_array() &&
          q["ci95_of_mean"].size() == 2 && q["ci95_of_mean"][0].is_number() && q["ci95_of_mean"][1].is_number()) {
        s.ok = true;
        s.mean = q["mean"].get<double>();
        s.std = q.value("std", json()).is_number() ? q["std"].get<double>() : 0.0;
        s.lo = q["ci95_of_mean"][0].get<double>();
        s.hi = q["ci95_of_mean"][1].get<double>();
      }
      r.q[name] = s;
    }
    // ISO 19906 references: the same for every member (they depend on the scene only).
    if (ok > 0) {
      const json m = read_json(dir / e["members_ok"][0].get<std::string>() / "summary.json");
      if (m.is_object() && m.contains("legs"))
        for (const auto& l : m["legs"]) {
          if (!l.contains("iso19906")) continue;
          std::vector<std::pair<std::string, double>> flat;
          flatten(l["iso19906"], "", flat);
          for (const auto& [k, v] : flat) {
            const std::string name = l.value("name", "leg") + "_iso_" + k;
            if (!r.iso.count(name) && std::find(iso_names.begin(), iso_names.end(), name) == iso_names.end())
              iso_names.push_back(name);
            r.iso[name] = v;
          }
        }
    }
  }

  // study.csv: a row a case.
  std::ostringstream csv;
  csv << "case";
  for (const auto& k : keys) csv << "," << k;
  csv << ",status,members";
  for (const auto& q : quantities) csv << "," << q << "_mean," << q << "_ci95_lo," << q << "_ci95_hi," << q << "_std";
  for (const auto& n : iso_names) csv << "," << n;
  csv << "\n";
  json jcases = json::array();
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const CaseResult& r = results[c];
    csv << fs::path(cases[c].folder).filename().string();
    json values = json::object();
    for (std::size_t k = 0; k < keys.size(); ++k) {
      csv << "," << csv_cell(cases[c].values[k]);
      double v;
      values[keys[k]] = as_number(cases[c].values[k], v) ? json(v) : json(cases[c].values[k]);
    }
    csv << "," << r.status << "," << r.members;
    json jq = json::object();
    for (const auto& q : quantities) {
      const auto it = r.q.find(q);
      if (it == r.q.end() || !it->second.ok) {
        csv << ",,,,";
        continue;
      }
      const Stat& s = it->second;
      csv << "," << num(s.mean) << "," << num(s.lo) << "," << num(s.hi) << "," << num(s.std);
      jq[q] = {{"mean", s.mean}, {"std", s.std}, {"ci95_of_mean", {s.lo, s.hi}}};
    }
    json jiso = json::object();
    for (const auto& n : iso_names) {
      const auto it = r.iso.find(n);
      csv << ",";
      if (it != r.iso.end()) {
        csv << num(it->second);
        jiso[n] = it->second;
      }
    }
    csv << "\n";
    jcases.push_back({{"case", fs::path(cases[c].folder).filename().string()},
                      {"values", values},
                      {"status", r.status},
                      {"members", r.members},
                      {"quantities", jq},
                      {"iso19906", jiso}});
  }
  bool recalibrate = false;
  for (const auto& k : keys) recalibrate = recalibrate || changes_calibration(k);
  const bool own_factors = factors_follow(keys, linked);
  std::vector<std::string> link_keys;
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (linked[k]) link_keys.push_back(keys[k]);
  json j = {{"keys", keys},
            {"interval", "95% confidence interval of the ensemble mean of each case (ensemble.json)"},
            {"percentile", "p99: the 99th percentile of a member's load-interval means, averaged over the members"},
            {"cases", jcases}};
  if (!link_keys.empty()) j["linked_keys"] = link_keys;
  if (own_factors)
    j["calibration_note"] =
        "the strength factors are linked to the varied keys: each case takes the factors given for it (from "
        "icedem calibrate SCENE --set KEY=VALUE at its values, where the study's command took them from there)";
  else if (recalibrate)
    j["calibration_note"] =
        "a varied key enters the bond calibration; every case keeps the scene's strength factors, so the cases "
        "differ from a calibrated material at that value (icedem calibrate SCENE --set KEY=VALUE gives its factors)";
  try {
    io::write_file_atomic(out / "study.csv", csv.str());
    io::write_file_atomic(out / "study.json", j.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "icedem sweep: cannot write the study tables in %s: %s\n", out.string().c_str(), e.what());
    return 2;
  }

  // Charts: x = the first varied key (its values, or the cases in order when they are not
  // numbers); one line per combination of the other keys; ISO references as dashed lines.
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    notes.push_back("gnuplot is not installed: no study charts (study.csv holds their data)");
    return 0;
  }
  bool numeric_x = true;
  for (const auto& c : cases) {
    double v;
    numeric_x = numeric_x && as_number(c.values[0], v);
  }
  std::vector<double> x(cases.size());
  std::vector<std::string> others(cases.size());
  std::vector<std::string> series_order;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    if (numeric_x) {
      as_number(cases[c].values[0], x[c]);
    } else {
      x[c] = static_cast<double>(c);
    }
    for (std::size_t k = 1; k < keys.size(); ++k)
      if (!linked[k]) others[c] += (others[c].empty() ? "" : ", ") + keys[k] + " = " + cases[c].values[k];
    if (std::find(series_order.begin(), series_order.end(), others[c]) == series_order.end())
      series_order.push_back(others[c]);
  }
  std::vector<Chart> charts;
  for (const auto& l : legs)
    charts.push_back({"study-" + l + "_Fx.png",
                      l + ": Fx, ensemble mean and 95% interval of each case",
                      "force (kN)",
                      1e-3,
                      {{l + "_Fx_max_N", "max"}, {l + "_Fx_p99_N", "99th percentile"}, {l + "_Fx_mean_N", "mean"}},
                      l + "_iso_"});
  charts.push_back(
      {"study-base_shear.png",
       "whole rig: base shear, ensemble mean and 95% interval of each case",
       "base shear (kN)",
       1e-3,
       {{"base_shear_max_N", "max"}, {"base_shear_p99_N", "99th percentile"}, {"base_shear_mean_N", "mean"}},
       ""});
  charts.push_back(
      {"study-overturning.png",
       "whole rig: overturning moment, ensemble mean and 95% interval of each case",
       "overturning moment (MN m)",
       1e-6,
       {{"overturning_max_Nm", "max"}, {"overturning_p99_Nm", "99th percentile"}, {"overturning_mean_Nm", "mean"}},
       ""});
  for (const Chart& ch : charts) {
    const fs::path png = out / ch.file;
    std::ostringstream g;
    g << "set terminal pngcairo size 1100,650 font 'sans,10' noenhanced\nset output " << gq(png.string()) << "\n"
      << "set title " << gq(ch.title) << "\nset xlabel " << gq(numeric_x ? keys[0] : keys[0] + " (case)") << "\n"
      << "set ylabel " << gq(ch.ylabel)
      << "\nset grid\nset key outside right top\nset offsets graph 0.05, graph 0.05\n";
    if (!numeric_x) {
      g << "set xtics (";
      for (std::size_t c = 0; c < cases.size(); ++c) g << (c ? ", " : "") << gq(cases[c].values[0]) << " " << c;
      g << ")\n";
    }
    std::vector<std::string> plots;
    int block = 0;
    for (const auto& s : series_order)
      for (const auto& [q, label] : ch.series) {
        std::ostringstream rows;
        int n = 0;
        for (std::size_t c = 0; c < cases.size(); ++c) {
          if (others[c] != s) continue;
          const auto it = results[c].q.find(q);
          if (it == results[c].q.end() || !it->second.ok) continue;
          rows << num(x[c]) << " " << num(it->second.mean * ch.scale) << " " << num(it->second.lo * ch.scale) << " "
               << num(it->second.hi * ch.scale) << "\n";
          ++n;
        }
        if (!n) continue;
        g << "$d" << block << " << EOD\n" << rows.str() << "EOD\n";
        plots.push_back("$d" + std::to_string(block) + " using 1:2:3:4 with yerrorlines lw 2 title " +
                        gq(s.empty() ? label : label + " (" + s + ")"));
        ++block;
      }
    if (!ch.iso_prefix.empty())
      for (const auto& name : iso_names) {
        if (name.rfind(ch.iso_prefix, 0) != 0) continue;
        std::ostringstream rows;
        int n = 0;
        for (std::size_t c = 0; c < cases.size(); ++c) {
          const auto it = results[c].iso.find(name);
          if (it == results[c].iso.end() || !others[c].empty()) continue;  // one line: single-key studies
          rows << num(x[c]) << " " << num(it->second * ch.scale) << "\n";
          ++n;
        }
        if (!n) continue;
        g << "$d" << block << " << EOD\n" << rows.str() << "EOD\n";
        std::string label = name.substr(ch.iso_prefix.size());  // crushing_arctic_CR_2.8MPa_N
        if (label.size() > 2 && label.compare(label.size() - 2, 2, "_N") == 0) label.resize(label.size() - 2);
        for (char& c : label)
          if (c == '_') c = ' ';
        plots.push_back("$d" + std::to_string(block) + " using 1:2 with linespoints dt 2 lw 1 title " +
                        gq("ISO 19906: " + label));
        ++block;
      }
    if (plots.empty()) continue;
    g << "plot ";
    for (std::size_t k = 0; k < plots.size(); ++k) g << (k ? ", \\\n     " : "") << plots[k];
    g << "\n";
    const std::string script = png.string() + ".gp";
    io::write_file_atomic(script, g.str());
    const int rc = std::system(("gnuplot " + shell_word(script) + " 2>" + shell_word(png.string() + ".err")).c_str());
    if (rc != 0) {
      std::ifstream e(png.string() + ".err");
      std::stringstream ss;
      ss << e.rdbuf();
      notes.push_back(ch.file + " not drawn: gnuplot failed: " + ss.str());
    } else {
      fs::remove(png.string() + ".err");
    }
  }
  return 0;
}

}  // namespace icedem::app
