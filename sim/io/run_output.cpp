#include "sim/io/run_output.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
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
// Reads back the rows of a loads.csv written by LoadWriter (for a resumed run).
std::vector<LoadSample> read_rows(const std::string& path, const std::vector<LegSpec>& legs, double upto,
                                  std::vector<std::string>& lines) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path + " to resume");
  std::vector<LoadSample> rows;
  std::string header;
  std::getline(in, header);
  lines.push_back(header);
  for (std::string line; std::getline(in, line);) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) v.push_back(std::stod(c));
    if (v.empty() || v[0] > upto + 1e-12) break;
    LoadSample s{v[0], {}};
    std::size_t col = 1;
    for (const auto& l : legs) {
      if (col + 6 > v.size()) throw std::runtime_error(path + ": row with too few columns");
      s.legs.push_back({{v[col], v[col + 1], v[col + 2]}, {v[col + 3], v[col + 4], v[col + 5]}, {0, 0, 0}});
      col += 6;
      if (l.compliant.enabled)
        s.legs.back().offset = physics::norm(l.compliant.direction) > 0
                                   ? (v[col++] / physics::norm(l.compliant.direction)) * l.compliant.direction
                                   : physics::Vec3{0, 0, 0};
    }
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
  f_ << "time_s";
  for (const auto& l : legs_) {
    for (const char* c : {"Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm"}) f_ << "," << l.name << "_" << c;
    if (l.compliant.enabled) f_ << "," << l.name << "_displacement_m";
  }
  f_ << ",base_shear_x_N,base_shear_y_N,base_shear_N,overturning_x_Nm,overturning_y_Nm,overturning_Nm\n";
  f_ << std::setprecision(9);
}

void LoadWriter::write(const std::vector<LoadSample>& samples) {
  for (const auto& s : samples) {
    f_ << s.time;
    for (std::size_t k = 0; k < s.legs.size(); ++k) {
      const auto& l = s.legs[k];
      f_ << "," << l.force.x << "," << l.force.y << "," << l.force.z << "," << l.moment.x << "," << l.moment.y << ","
         << l.moment.z;
      if (legs_[k].compliant.enabled) f_ << "," << physics::norm(l.offset);
    }
    const RigTotals t = rig_totals(s);
    f_ << "," << t.shear_x << "," << t.shear_y << "," << t.shear << "," << t.moment_x << "," << t.moment_y << ","
       << t.moment << "\n";
    kept_.push_back(s);
  }
  f_.flush();
}

LoadSummary summarise(const std::vector<LoadSample>& samples, const std::vector<LegSpec>& legs, double dt) {
  LoadSummary out;
  auto series = [&](auto get) {
    std::vector<double> v;
    v.reserve(samples.size());
    for (const auto& s : samples) v.push_back(get(s));
    return series_stats(v, dt);
  };
  for (std::size_t k = 0; k < legs.size(); ++k) {
    LegSummary ls;
    ls.name = legs[k].name;
    ls.fx = series([k](const LoadSample& s) { return s.legs[k].force.x; });
    ls.fy = series([k](const LoadSample& s) { return s.legs[k].force.y; });
    ls.fz = series([k](const LoadSample& s) { return s.legs[k].force.z; });
    ls.mx = series([k](const LoadSample& s) { return s.legs[k].moment.x; });
    ls.my = series([k](const LoadSample& s) { return s.legs[k].moment.y; });
    ls.mz = series([k](const LoadSample& s) { return s.legs[k].moment.z; });
    ls.horizontal = series([k](const LoadSample& s) { return std::hypot(s.legs[k].force.x, s.legs[k].force.y); });
    for (const auto& s : samples)
      if (s.legs[k].force.x != 0.0 || s.legs[k].force.y != 0.0) {
        ls.first_load_s = s.time;
        break;
      }
    out.legs.push_back(ls);
  }
  out.shear = series([](const LoadSample& s) { return rig_totals(s).shear; });
  out.moment = series([](const LoadSample& s) { return rig_totals(s).moment; });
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
    int col = 2;
    for (const auto& l : legs) {
      g << "set title '" << l.name << "'\nset ylabel 'force (kN)'\nset xlabel 'time (s)'\n"
        << "plot '" << csv << "' every ::1 using 1:($" << col
        << "/1000) with lines lw 1 title 'Fx', '' every ::1 using 1:($" << col + 1
        << "/1000) with lines lw 1 title 'Fy'\n";
      col += 6 + (l.compliant.enabled ? 1 : 0);
    }
    g << "set title 'whole rig'\nset ylabel 'base shear (kN)'\nset y2label 'overturning moment (MN m)'\nset y2tics\n"
      << "plot '" << csv << "' every ::1 using 1:($" << col + 2
      << "/1000) with lines title 'base shear', '' every ::1 using 1:($" << col + 5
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
