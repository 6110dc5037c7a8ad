#include "sim/io/run_output.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

namespace icedem::io {

RigTotals rig_totals(const LoadSample& s) {
  RigTotals t{0, 0, 0, 0, 0, 0};
  for (const auto& l : s.legs) {
    t.shear_x += l.force.x;
    t.shear_y += l.force.y;
    t.moment_x += l.moment.x;
    t.moment_y += l.moment.y;
  }
  t.shear = std::hypot(t.shear_x, t.shear_y);
  t.moment = std::hypot(t.moment_x, t.moment_y);
  return t;
}

namespace {
const char* const kComponents[6] = {"Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm"};

// The columns of loads.csv in order, each with the value it holds of a sample. A leg's columns:
// the six components at the sample's step, its displacement (compliant legs), then over the
// interval the means, maxima and minima of the six (`<leg>_Fx_mean_N`, `_max_`, `_min_`) and
// the largest horizontal force; then the rig's totals at the step and over the interval, and
// the interval's step count.
struct Column {
  std::string name;
  std::function<double(const LoadSample&)> get;
  std::function<void(LoadSample&, double)> set;
};

std::vector<Column> columns(const std::vector<LegSpec>& legs) {
  std::vector<Column> c;
  c.push_back({"time_s", [](const LoadSample& s) { return s.time; }, [](LoadSample& s, double v) { s.time = v; }});
  using V3 = physics::Vec3 LegLoad::*;
  auto comp = [](physics::Vec3& v, int k) -> double& { return k == 0 ? v.x : (k == 1 ? v.y : v.z); };
  auto value = [](const physics::Vec3& v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); };
  for (std::size_t l = 0; l < legs.size(); ++l) {
    auto group = [&](const std::string& suffix, V3 f, V3 m) {
      for (int k = 0; k < 6; ++k) {
        std::string unit = kComponents[k];
        const std::size_t us = unit.find('_');
        const std::string name = legs[l].name + "_" + unit.substr(0, us) + suffix + unit.substr(us);
        const V3 field = k < 3 ? f : m;
        const int e = k % 3;
        c.push_back({name, [=](const LoadSample& s) { return value(s.legs[l].*field, e); },
                     [=](LoadSample& s, double v) { comp(s.legs[l].*field, e) = v; }});
      }
    };
    group("", &LegLoad::force, &LegLoad::moment);
    if (legs[l].compliant.enabled) {
      const physics::Vec3 d = legs[l].compliant.direction;
      c.push_back({legs[l].name + "_displacement_m",
                   [=](const LoadSample& s) { return physics::norm(s.legs[l].offset); },
                   [=](LoadSample& s, double v) {
                     const double n = physics::norm(d);
                     s.legs[l].offset = n > 0 ? (v / n) * d : physics::Vec3{0, 0, 0};
                   }});
    }
    group("_mean", &LegLoad::mean_force, &LegLoad::mean_moment);
    group("_max", &LegLoad::max_force, &LegLoad::max_moment);
    group("_min", &LegLoad::min_force, &LegLoad::min_moment);
    c.push_back({legs[l].name + "_Fh_max_N", [=](const LoadSample& s) { return s.legs[l].max_horizontal; },
                 [=](LoadSample& s, double v) { s.legs[l].max_horizontal = v; }});
  }
  // The rig's totals at the step follow from the legs' columns (written, not read back).
  const char* totals[6] = {"base_shear_x_N",   "base_shear_y_N",   "base_shear_N",
                           "overturning_x_Nm", "overturning_y_Nm", "overturning_Nm"};
  for (int k = 0; k < 6; ++k)
    c.push_back({totals[k],
                 [k](const LoadSample& s) {
                   const RigTotals t = rig_totals(s);
                   const double v[6] = {t.shear_x, t.shear_y, t.shear, t.moment_x, t.moment_y, t.moment};
                   return v[k];
                 },
                 nullptr});
  using R = double RigLoad::*;
  auto rig = [&](const char* name, R f) {
    c.push_back({name, [f](const LoadSample& s) { return s.rig.*f; }, [f](LoadSample& s, double v) { s.rig.*f = v; }});
  };
  rig("base_shear_mean_N", &RigLoad::mean_shear);
  rig("base_shear_max_N", &RigLoad::max_shear);
  rig("overturning_mean_Nm", &RigLoad::mean_overturning);
  rig("overturning_max_Nm", &RigLoad::max_overturning);
  c.push_back({"steps", [](const LoadSample& s) { return static_cast<double>(s.steps); },
               [](LoadSample& s, double v) { s.steps = static_cast<int>(std::lround(v)); }});
  return c;
}

// Reads back the rows of a loads.csv written by LoadWriter (for a resumed run, `icedem
// summary`, shielding): the columns are found by their header names.
std::vector<LoadSample> read_rows(const std::string& path, const std::vector<LegSpec>& legs, double upto,
                                  std::vector<std::string>& lines) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string header;
  std::getline(in, header);
  lines.push_back(header);
  std::map<std::string, std::size_t> at;
  {
    std::stringstream hs(header);
    std::size_t k = 0;
    for (std::string name; std::getline(hs, name, ',');) at[name] = k++;
  }
  const std::vector<Column> cols = columns(legs);
  std::vector<std::pair<std::size_t, const Column*>> read;
  for (const Column& c : cols) {
    if (!c.set) continue;
    const auto it = at.find(c.name);
    if (it == at.end())
      throw std::invalid_argument(path + ": no column '" + c.name + "'" +
                                  (c.name.find("_mean_") != std::string::npos || c.name == "steps"
                                       ? " (written by an icedem that sampled the loads instead of "
                                         "counting every step: run the scene again)"
                                       : " (the file does not belong to this scene's legs)"));
    read.emplace_back(it->second, &c);
  }
  std::vector<LoadSample> rows;
  std::size_t line_no = 1;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(std::stod(c));
    if (v.empty() || v[0] > upto + 1e-12) break;
    if (v.size() != at.size())
      throw std::invalid_argument(path + ": line " + std::to_string(line_no) + " has " + std::to_string(v.size()) +
                                  " columns, the header " + std::to_string(at.size()));
    LoadSample s{0, std::vector<LegLoad>(legs.size())};
    for (const auto& [k, c] : read) c->set(s, v[k]);
    rows.push_back(std::move(s));
    lines.push_back(line);
  }
  return rows;
}
}  // namespace

std::vector<LoadSample> read_loads(const std::string& path, const std::vector<LegSpec>& legs) {
  std::vector<std::string> lines;
  return read_rows(path, legs, 1e300, lines);
}

LoadWriter::LoadWriter(const std::string& path, const std::vector<LegSpec>& legs, double append_after,
                       const std::vector<LoadSample>* kept)
    : legs_(legs) {
  if (append_after >= 0) {
    // Keep the rows up to the checkpoint verbatim; later ones were written after it.
    std::vector<std::string> lines;
    kept_ = read_rows(path, legs, kept ? 1e300 : append_after, lines);
    if (kept) {
      // The checkpoint says how many rows it had seen; later rows were written after it.
      if (kept_.size() < kept->size())
        throw std::runtime_error(path + ": " + std::to_string(kept_.size()) + " rows, the checkpoint holds " +
                                 std::to_string(kept->size()) + " samples (the file was changed)");
      lines.resize(kept->size() + 1);
      kept_ = *kept;
    }
    const std::string tmp = path + ".tmp";
    {
      std::ofstream t(tmp, std::ios::trunc);
      for (const auto& l : lines) t << l << "\n";
      if (!t) throw std::runtime_error("cannot write " + tmp);
    }
    std::filesystem::rename(tmp, path);
    f_.open(path, std::ios::app);
    if (!f_) throw std::runtime_error("cannot write " + path);
    f_ << std::setprecision(9);
    return;
  }
  f_.open(path);
  if (!f_) throw std::runtime_error("cannot write " + path);
  const std::vector<Column> cols = columns(legs_);
  for (std::size_t k = 0; k < cols.size(); ++k) f_ << (k ? "," : "") << cols[k].name;
  f_ << "\n" << std::setprecision(9);
}

void LoadWriter::write(const std::vector<LoadSample>& samples) {
  const std::vector<Column> cols = columns(legs_);
  for (const auto& s : samples) {
    for (std::size_t k = 0; k < cols.size(); ++k) f_ << (k ? "," : "") << cols[k].get(s);
    f_ << "\n";
    kept_.push_back(s);
  }
  f_.flush();
}

LoadSummary summarise(const std::vector<LoadSample>& samples, const std::vector<LegSpec>& legs, double dt) {
  LoadSummary out;
  // The statistics of the series of interval means (the load history: mean, spread, events,
  // period), with the maximum and minimum of every step of the run.
  auto series = [&](auto mean, auto max, auto min) {
    std::vector<double> v;
    v.reserve(samples.size());
    for (const auto& s : samples) v.push_back(mean(s));
    SeriesStats st = series_stats(v, dt);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      st.max = k ? std::max(st.max, max(samples[k])) : max(samples[k]);
      st.min = k ? std::min(st.min, min(samples[k])) : min(samples[k]);
    }
    return st;
  };
  for (std::size_t k = 0; k < legs.size(); ++k) {
    LegSummary ls;
    ls.name = legs[k].name;
    using V3 = physics::Vec3 LegLoad::*;
    auto component = [&](V3 mean, V3 max, V3 min, double physics::Vec3::*e) {
      return series([=](const LoadSample& s) { return (s.legs[k].*mean).*e; },
                    [=](const LoadSample& s) { return (s.legs[k].*max).*e; },
                    [=](const LoadSample& s) { return (s.legs[k].*min).*e; });
    };
    using L = LegLoad;
    using P = physics::Vec3;
    ls.fx = component(&L::mean_force, &L::max_force, &L::min_force, &P::x);
    ls.fy = component(&L::mean_force, &L::max_force, &L::min_force, &P::y);
    ls.fz = component(&L::mean_force, &L::max_force, &L::min_force, &P::z);
    ls.mx = component(&L::mean_moment, &L::max_moment, &L::min_moment, &P::x);
    ls.my = component(&L::mean_moment, &L::max_moment, &L::min_moment, &P::y);
    ls.mz = component(&L::mean_moment, &L::max_moment, &L::min_moment, &P::z);
    auto mean_h = [k](const LoadSample& s) { return std::hypot(s.legs[k].mean_force.x, s.legs[k].mean_force.y); };
    ls.horizontal = series(
        mean_h, [k](const LoadSample& s) { return s.legs[k].max_horizontal; }, mean_h);
    for (const auto& s : samples)
      if (s.legs[k].max_horizontal > 0.0) {
        ls.first_load_s = s.time;
        break;
      }
    out.legs.push_back(ls);
  }
  auto shear = [](const LoadSample& s) { return s.rig.mean_shear; };
  auto moment = [](const LoadSample& s) { return s.rig.mean_overturning; };
  out.shear = series(
      shear, [](const LoadSample& s) { return s.rig.max_shear; }, shear);
  out.moment = series(
      moment, [](const LoadSample& s) { return s.rig.max_overturning; }, moment);
  return out;
}

FrontLeg front_by_first_contact(const std::vector<LegSummary>& legs) {
  FrontLeg f;
  for (std::size_t k = 0; k < legs.size(); ++k)
    if (legs[k].first_load_s >= 0 && (f.leg < 0 || legs[k].first_load_s < legs[f.leg].first_load_s))
      f.leg = static_cast<int>(k);
  if (f.leg < 0) return f;
  for (std::size_t k = 0; k < legs.size(); ++k)
    if (static_cast<int>(k) != f.leg && legs[k].first_load_s == legs[f.leg].first_load_s)
      f.tied.push_back(static_cast<int>(k));
  return f;
}

std::string plot_loads(const std::string& csv, const std::string& png, const std::vector<LegSpec>& legs) {
  if (legs.empty()) return "no legs";
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) return "gnuplot is not installed";
  const std::string script = png + ".gp";
  {
    std::ofstream g(script);
    const int rows = static_cast<int>(legs.size()) + 1;
    g << "set terminal pngcairo size 1200," << 260 * rows << " font 'sans,10'\n"
      << "set output '" << png << "'\nset datafile separator ','\nset key top right\nset grid\n"
      << "set multiplot layout " << rows << ",1\n";
    const std::vector<Column> cols = columns(legs);
    auto col = [&](const std::string& name) {  // gnuplot's 1-based column of `name`
      for (std::size_t k = 0; k < cols.size(); ++k)
        if (cols[k].name == name) return static_cast<int>(k) + 1;
      throw std::logic_error("loads.csv has no column " + name);
    };
    for (const auto& l : legs) {
      g << "set title '" << l.name << " (means over each load interval; the largest horizontal force of a step)'\n"
        << "set ylabel 'force (kN)'\nset xlabel 'time (s)'\n"
        << "plot '" << csv << "' every ::1 using 1:($" << col(l.name + "_Fh_max_N")
        << "/1000) with lines lw 1 lc rgb '#bbbbbb' title '|Fh| max', '' every ::1 using 1:($"
        << col(l.name + "_Fx_mean_N") << "/1000) with lines lw 1 title 'Fx', '' every ::1 using 1:($"
        << col(l.name + "_Fy_mean_N") << "/1000) with lines lw 1 title 'Fy'\n";
    }
    g << "set title 'whole rig (means over each load interval)'\nset ylabel 'base shear (kN)'\n"
      << "set y2label 'overturning moment (MN m)'\nset y2tics\n"
      << "plot '" << csv << "' every ::1 using 1:($" << col("base_shear_mean_N")
      << "/1000) with lines title 'base shear', '' every ::1 using 1:($" << col("overturning_mean_Nm")
      << "/1e6) axes x1y2 with lines title 'overturning moment'\nunset multiplot\n";
  }
  const int rc = std::system(("gnuplot '" + script + "' 2>'" + png + ".err'").c_str());
  if (rc != 0) {
    std::ifstream e(png + ".err");
    std::stringstream ss;
    ss << e.rdbuf();
    return "gnuplot failed: " + ss.str();
  }
  std::remove((png + ".err").c_str());
  return "";
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char b[32];
  if (s < 119.5) {
    std::snprintf(b, sizeof b, "%.0fs", s);
  } else if (s < 7170) {
    const long t = std::lround(s);
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  } else {
    const long m = std::lround(s / 60);
    std::snprintf(b, sizeof b, "%ldh%02ldm", m / 60, m % 60);
  }
  return b;
}

}  // namespace icedem::io
