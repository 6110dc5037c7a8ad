#include "sim/io/jam_output.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace icedem::io {

std::vector<std::pair<double, double>> jam_zone(const Structure& s) {
  using P = std::pair<double, double>;
  std::vector<P> pts;
  for (const auto& l : s.legs) pts.emplace_back(l.x, l.y);
  if (pts.size() < 2) return {};
  if (pts.size() == 2) {
    // Plan half-width of the wider leg, from its members.
    double half = 0;
    for (const auto& m : s.members) {
      const auto& l = s.legs[m.leg];
      for (const auto& e : {std::pair{m.a, m.r0}, std::pair{m.b, m.r1}})
        half = std::max(half, std::hypot(e.first.x - l.x, e.first.y - l.y) + e.second);
    }
    const double dx = pts[1].first - pts[0].first, dy = pts[1].second - pts[0].second;
    const double len = std::hypot(dx, dy);
    if (!(len > 0)) return {};
    const double nx = -dy / len * half, ny = dx / len * half;
    return {{pts[0].first - nx, pts[0].second - ny},
            {pts[1].first - nx, pts[1].second - ny},
            {pts[1].first + nx, pts[1].second + ny},
            {pts[0].first + nx, pts[0].second + ny}};
  }
  // Andrew's monotone chain: lower then upper hull, counter-clockwise.
  std::sort(pts.begin(), pts.end());
  auto cross = [](const P& o, const P& a, const P& b) {
    return (a.first - o.first) * (b.second - o.second) - (a.second - o.second) * (b.first - o.first);
  };
  std::vector<P> h(2 * pts.size());
  std::size_t k = 0;
  for (const auto& p : pts) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p) <= 0) --k;
    h[k++] = p;
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h.size() >= 3 ? h : std::vector<P>{};
}

JamSummary summarise_jams(const std::vector<JamStats>& rows, double m, double interval) {
  JamSummary s;
  s.samples = static_cast<int>(rows.size());
  JamEvent cur;
  bool open = false;
  for (const auto& r : rows) {
    s.zone_mass_max = std::max(s.zone_mass_max, m * r.zone_particles);
    s.zone_broken_max = std::max(s.zone_broken_max, m * r.zone_broken);
    s.zone_mass_mean += m * r.zone_particles;
    s.zone_broken_mean += m * r.zone_broken;
    s.max_jam_mass = std::max(s.max_jam_mass, m * r.jam_particles);
    s.max_floe_mass = std::max(s.max_floe_mass, m * r.largest_jam);
    if (r.floes_on_legs > 0) {
      if (!open) {
        cur = JamEvent{r.time, r.time, 0, 0};
        open = true;
      }
      cur.end = r.time;
      cur.max_floes = std::max(cur.max_floes, r.floes_on_legs);
      cur.max_mass = std::max(cur.max_mass, m * r.jam_particles);
    } else if (open) {
      s.events.push_back(cur);
      open = false;
    }
  }
  if (open) s.events.push_back(cur);
  if (!rows.empty()) {
    s.zone_mass_mean /= rows.size();
    s.zone_broken_mean /= rows.size();
  }
  for (const auto& e : s.events) {
    const double d = e.end - e.start + interval;
    s.total_duration += d;
    s.longest = std::max(s.longest, d);
  }
  return s;
}

namespace {
const char* kHeader =
    "time_s,floes_on_2plus_legs,jam_mass_kg,largest_jam_floe_kg,zone_ice_mass_kg,zone_broken_ice_mass_kg";
}

std::vector<JamStats> read_jams(const std::string& path, double mass, double up_to, std::vector<std::string>* lines) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<JamStats> rows;
  std::string line;
  if (std::getline(in, line) && lines) lines->push_back(line);
  while (std::getline(in, line)) {
    std::istringstream is(line);
    JamStats r;
    char c;
    double jm, lm, zm, zb;
    if (!(is >> r.time >> c >> r.floes_on_legs >> c >> jm >> c >> lm >> c >> zm >> c >> zb))
      throw std::runtime_error(path + ": malformed row '" + line + "'");
    if (r.time > up_to + 1e-9) break;
    r.jam_particles = std::llround(jm / mass);
    r.largest_jam = std::llround(lm / mass);
    r.zone_particles = std::llround(zm / mass);
    r.zone_broken = std::llround(zb / mass);
    rows.push_back(r);
    if (lines) lines->push_back(line);
  }
  return rows;
}

JamWriter::JamWriter(const std::string& path, double particle_mass, double append_after,
                     const std::vector<JamStats>* kept)
    : mass_(particle_mass) {
  if (append_after >= 0) {
    // Keep the rows up to the checkpoint verbatim; later ones were written after it.
    std::vector<std::string> keep;
    if (std::filesystem::exists(path)) rows_ = read_jams(path, mass_, kept ? 1e300 : append_after, &keep);
    if (kept) {
      // The checkpoint says how many rows it had seen (full precision); later ones came after it.
      if (keep.size() < kept->size() + 1)
        throw std::runtime_error(path + ": fewer rows than the checkpoint holds (the file was changed)");
      keep.resize(kept->size() + 1);
      rows_ = *kept;
    }
    const std::string tmp = path + ".tmp";
    {
      std::ofstream t(tmp, std::ios::trunc);
      if (keep.empty()) keep.push_back(kHeader);
      for (const auto& l : keep) t << l << "\n";
      if (!t) throw std::runtime_error("cannot write " + tmp);
    }
    std::filesystem::rename(tmp, path);
    f_.open(path, std::ios::app);
  } else {
    f_.open(path);
    f_ << kHeader << "\n";
  }
  if (!f_) throw std::runtime_error("cannot write " + path);
  f_ << std::setprecision(9);
}

void JamWriter::write(const JamStats& s) {
  rows_.push_back(s);
  f_ << s.time << "," << s.floes_on_legs << "," << mass_ * s.jam_particles << "," << mass_ * s.largest_jam << ","
     << mass_ * s.zone_particles << "," << mass_ * s.zone_broken << "\n";
  f_.flush();
}

}  // namespace icedem::io
