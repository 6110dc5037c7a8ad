#include "app/rerender.h"

#include <algorithm>
#include <map>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "render/egl_context.h"
#include "sim/render_contract.h"
#include "render/frame_sink.h"
#include "render/renderer.h"
#include "sim/io/run_output.h"
#include "sim/physics/structure_contact.h"
#include "sim/io/vtk_reader.h"
#include "sim/io/vtk_writer.h"
#include "app/video.h"
#include "sim/scene/scene_toml.h"

namespace icedem::app {

namespace fs = std::filesystem;

namespace {

struct Snapshot {
  double time = 0;
  std::vector<double> x, v, damage, floe, bond_state, bond_damage;  // flat arrays as stored
  std::vector<double> lines;                                        // the bonds' particle pairs
};

Snapshot read_snapshot(const std::string& file) {
  io::VtpData d = io::read_vtp(file);
  auto need = [&](std::map<std::string, std::vector<double>>& m, const char* name) {
    auto it = m.find(name);
    if (it == m.end())
      throw std::runtime_error(file + ": no " + std::string(name) + " array (not an icedem ice snapshot)");
    return std::move(it->second);
  };
  Snapshot s;
  const std::vector<double> t = need(d.field, "TIME");
  if (t.empty()) throw std::runtime_error(file + ": empty TIME");
  s.time = t[0];
  s.x = std::move(d.coords);
  s.lines = std::move(d.line_connectivity);
  s.v = need(d.point, "velocity");
  s.damage = need(d.point, "damage");
  s.floe = need(d.point, "floe");
  const std::vector<double> cells = need(d.cell, "bond_state");
  if (cells.size() < d.verts) throw std::runtime_error(file + ": bond_state shorter than the vertices");
  s.bond_state.assign(cells.begin() + static_cast<long>(d.verts), cells.end());  // verts (older files) come first
  // Bond damage (files before it: none, a softening bond is then drawn at half damage).
  if (auto it = d.cell.find("bond_damage"); it != d.cell.end())
    s.bond_damage.assign(it->second.begin() + static_cast<long>(d.verts), it->second.end());
  else
    for (double st : s.bond_state) s.bond_damage.push_back(st == render_contract::kStatusBroken ? 1.0 : 0.5 * (st > 0));
  return s;
}

}  // namespace

// A stem in `dir` whose output (stem + ext) and log (stem + ".log") are both free: base,
// else base_2, base_3, ... (`force`: base, whether or not they exist).
std::string free_stem(const fs::path& dir, const std::string& base, const std::string& ext, bool force) {
  auto taken = [&](const std::string& stem) {
    return fs::exists(dir / (stem + ext)) || fs::exists(dir / (stem + ".log"));
  };
  if (force || !taken(base)) return base;
  for (int k = 2;; ++k)
    if (const std::string stem = base + "_" + std::to_string(k); !taken(stem)) return stem;
}

// The time of the largest horizontal load of leg `which` (a name or a 1-based number).
double peak_time(const std::vector<LoadSample>& loads, const std::vector<LegSpec>& legs, const std::string& which,
                 std::string& leg_name) {
  int k = -1;
  for (std::size_t i = 0; i < legs.size(); ++i)
    if (legs[i].name == which) k = static_cast<int>(i);
  if (k < 0 && !which.empty() && which.find_first_not_of("0123456789") == std::string::npos) k = std::stoi(which) - 1;
  if (k < 0 || k >= static_cast<int>(legs.size())) {
    std::string names;
    for (const auto& l : legs) names += (names.empty() ? "" : ", ") + l.name;
    throw std::runtime_error("--at peak:" + which + ": no such leg (the legs: " + names + ", or 1.." +
                             std::to_string(legs.size()) + ")");
  }
  leg_name = legs[k].name;
  double best = -1, t = 0;
  for (const LoadSample& s : loads)
    if (s.legs[k].max_horizontal > best) best = s.legs[k].max_horizontal, t = s.time;
  if (best < 0) throw std::runtime_error("--at peak:" + which + ": loads.csv holds no samples");
  return t;
}

// Per particle: 1 when its floe (the snapshot's labels) touches two legs or more within
// `reach` (the run's jam count: sim/backend/kernels/analysis.h, JamMark), the legs at rest.
std::vector<int> jammed_particles(const Snapshot& s, const Structure& st, double radius, double reach) {
  const std::size_t n = s.floe.size();
  std::vector<int> out(n, 0);
  if (st.legs.size() < 2) return out;
  // Each leg's box, grown by the reach, to skip the members of legs far away.
  std::vector<std::array<double, 6>> box(st.legs.size(), {1e300, 1e300, 1e300, -1e300, -1e300, -1e300});
  for (const physics::Member& m : st.members) {
    auto& b = box[m.leg];
    const double g = std::max(m.r0, m.r1) + radius + reach;
    for (const physics::Vec3& p : {m.a, m.b})
      for (int c = 0; c < 3; ++c) {
        const double v = c == 0 ? p.x : c == 1 ? p.y : p.z;
        b[c] = std::min(b[c], v - g), b[3 + c] = std::max(b[3 + c], v + g);
      }
  }
  std::map<long long, int> floe_legs;
  std::vector<int> legs(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const physics::Vec3 x{s.x[3 * i], s.x[3 * i + 1], s.x[3 * i + 2]};
    for (const physics::Member& m : st.members) {
      const auto& b = box[m.leg];
      if (x.x < b[0] || x.y < b[1] || x.z < b[2] || x.x > b[3] || x.y > b[4] || x.z > b[5]) continue;
      if (physics::member_contact(m, {0, 0, 0}, x, radius + reach).mode != physics::kNoContact) legs[i] |= 1 << m.leg;
    }
    if (legs[i]) floe_legs[static_cast<long long>(s.floe[i])] |= legs[i];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = floe_legs.find(static_cast<long long>(s.floe[i]));
    if (it != floe_legs.end()) out[i] = __builtin_popcount(static_cast<unsigned>(it->second)) >= 2;
  }
  return out;
}

int rerender(const RerenderOptions& o) {
  const fs::path dir(o.run_dir);
  const fs::path pvd = dir / "vtk" / "ice.pvd";
  if (!fs::exists(dir / "resolved.toml") || !fs::exists(pvd)) {
    std::cerr << "icedem render: " << dir.string()
              << " has no resolved.toml and vtk/ice.pvd (run with output.snapshot_interval > 0)\n";
    return 2;
  }
  scene::SceneDesc d = scene::load_scene((dir / "resolved.toml").string());
  auto& r = d.render;
  if (!o.camera.empty()) r.camera = o.camera;
  if (!o.color.empty()) r.color = o.color;
  if (!o.format.empty()) r.format = o.format;
  if (!o.layout.empty()) r.layout = o.layout;
  if (o.width > 0) r.width = o.width;
  if (o.height > 0) r.height = o.height;
  if (o.samples > 0) r.samples = o.samples;
  if (r.width % 2 || r.height % 2) {
    std::cerr << "icedem render: width and height must be even\n";
    return 2;
  }
  std::vector<std::string> files;
  std::vector<double> times;
  try {
    for (const auto& e : io::read_pvd(pvd.string()))
      if (e.part == 0) files.push_back((dir / "vtk" / e.file).string()), times.push_back(e.time);  // part 1: the legs
  } catch (const std::runtime_error& e) {
    std::cerr << "icedem render: " << e.what() << "\n";
    return 2;
  }
  if (files.empty()) {
    std::cerr << "icedem render: " << pvd.string() << " lists no snapshots\n";
    return 2;
  }
  std::vector<LoadSample> loads;
  if (fs::exists(dir / "loads.csv")) loads = io::read_loads((dir / "loads.csv").string(), d.structure.legs);
  // --at: one still of the snapshot nearest to the time asked for (or to a leg's peak load).
  std::size_t still = files.size();
  std::string still_what;
  if (!o.at.empty()) {
    double t = 0;
    try {
      if (o.at.rfind("peak:", 0) == 0) {
        if (loads.empty())
          throw std::runtime_error("--at " + o.at + ": " + (dir / "loads.csv").string() + " is missing");
        std::string leg;
        t = peak_time(loads, d.structure.legs, o.at.substr(5), leg);
        for (char& c : leg)
          if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';  // a file name
        still_what = "peak_" + leg;
      } else {
        std::size_t used = 0;
        t = std::stod(o.at, &used);
        if (used != o.at.size() || !(t >= 0)) throw std::invalid_argument("");
        still_what = "t";
      }
    } catch (const std::invalid_argument&) {
      std::cerr << "icedem render: --at " << o.at << ": expected a time in seconds (>= 0) or peak:LEG\n";
      return 2;
    } catch (const std::runtime_error& e) {
      std::cerr << "icedem render: " << e.what() << "\n";
      return 2;
    }
    still = 0;
    for (std::size_t k = 1; k < times.size(); ++k)
      if (std::abs(times[k] - t) < std::abs(times[still] - t)) still = k;
    char b[64];
    std::snprintf(b, sizeof b, "%s%s%.3fs", still_what.c_str(), still_what == "t" ? "" : "_t", times[still]);
    still_what = b;
    std::cout << "the snapshot nearest to " << t << " s is at " << times[still] << " s\n";
  }
  const double fps = o.fps > 0 ? o.fps : 1.0 / std::max(1e-9, d.output.snapshot_interval);

  render::EglContext ctx({});
  // The bonds of the scene, in the same order as the snapshots' lines.
  const auto& sp = d.sheet.spec;
  HostState s0;
  SheetSpec spec = sp;
  build_sheet(spec, s0);
  RenderSetup setup = render_setup(d, s0);
  const physics::Vec3 origin = setup.origin;
  const render::RenderSettings& rs = setup.settings;
  // A just-broken bond stays visible for the same simulated time as in the live film
  // (fade_frames at render.fps), here counted in snapshots; at least 2 where snapshots are
  // far apart. With snapshot_interval = 1 / fps the frames are the live film's.
  const double fade_s = setup.settings.fade_frames / std::max(1.0, double(d.render.fps));
  setup.settings.fade_frames = std::max(2.f, float(fade_s / std::max(1e-9, d.output.snapshot_interval)));
  render::Renderer ren(setup.settings, setup.frame, setup.legs, s0.size(), setup.bond_pairs);
  std::cout << "rendering " << (still < files.size() ? 1 : files.size()) << " snapshot(s) on " << ctx.description()
            << ", " << ren.samples() << " sample(s) a pixel, spheres "
            << (ren.compute_spheres() ? "by compute passes" : "as impostors") << "\n";
  // The output: a name of its own, never an earlier render's (unless --force), and a log.
  const bool one = still < files.size();
  const std::string base = (one ? "still_" : "render_") + (r.layout == "quad" ? std::string("quad") : r.camera) + "_" +
                           r.color + (one ? "_" + still_what : "");
  const std::string ext = one ? ".png" : r.format == "png" ? "_frames" : ".mp4";
  const std::string stem = free_stem(dir, base, ext, o.force);
  const fs::path target = dir / (stem + ext);
  std::ofstream log(dir / (stem + ".log"));
  if (!log) {
    std::cerr << "icedem render: cannot write " << (dir / (stem + ".log")).string() << "\n";
    return 1;
  }
  log << "icedem render " << dir.string() << "\ncamera " << r.camera << ", colour " << r.color << ", " << r.width << "x"
      << r.height << ", " << ren.samples() << " sample(s) a pixel, depth cues " << (r.depth_cues ? "on" : "off")
      << ", spheres " << (ren.compute_spheres() ? "by compute passes" : "as impostors")
      << "\nrenderer: " << ctx.description() << "\n";
  std::unique_ptr<render::FrameSink> sink;
  if (one)
    sink = render::make_png_file_sink(target.string(), r.width, r.height);
  else
    sink = r.format == "png" ? render::make_png_sink(target.string(), r.width, r.height)
                             : render::make_mp4_sink(target.string(), r.width, r.height, fps, r.crf);
  render::AsyncSink async(std::move(sink));
  std::size_t next_load = 0;
  std::vector<float> pos(4 * s0.size()), key(s0.size()), bonds(s0.bonds.size(), 0.f);
  std::vector<std::uint8_t> rgba;
  for (std::size_t f = one ? still : 0; f < (one ? still + 1 : files.size()); ++f) {
    const Snapshot snap = read_snapshot(files[f]);
    if (snap.x.size() != 3 * s0.size() || snap.bond_state.size() != s0.bonds.size())
      throw std::runtime_error(files[f] + ": particle or bond count differs from the scene");
    if (f == 0)
      for (std::size_t k = 0; k < s0.bonds.size(); ++k)
        if (snap.lines[2 * k] != s0.bonds[k].i || snap.lines[2 * k + 1] != s0.bonds[k].j)
          throw std::runtime_error(files[f] + ": bond " + std::to_string(k) +
                                   " joins other particles than the scene's");
    // As the live film: 0.25 R of reach (app/run_session.cpp), a negative radius when jammed.
    const std::vector<int> jammed = jammed_particles(snap, d.structure, 0.5 * sp.diameter, 0.125 * sp.diameter);
    for (std::size_t i = 0; i < s0.size(); ++i) {
      for (int c = 0; c < 3; ++c)
        pos[4 * i + c] = float(snap.x[3 * i + c] - (c == 0 ? origin.x : c == 1 ? origin.y : origin.z));
      pos[4 * i + 3] = float((jammed[i] ? -0.5 : 0.5) * sp.diameter);
      const double sx = snap.v[3 * i], sy = snap.v[3 * i + 1], sz = snap.v[3 * i + 2];
      key[i] = rs.color == render::ColorMode::kBondState ? float(snap.damage[i])
               : rs.color == render::ColorMode::kFloe    ? float(snap.floe[i])
               : rs.color == render::ColorMode::kSpeed   ? float(std::sqrt(sx * sx + sy * sy + sz * sz))
                                                         : float(d.water.level - snap.x[3 * i + 2]);
    }
    for (std::size_t k = 0; k < bonds.size(); ++k) {
      bonds[k] = render_contract::bond_code(static_cast<int>(snap.bond_state[k]), float(snap.bond_damage[k]), bonds[k],
                                            float(f));
    }
    while (next_load < loads.size() && loads[next_load].time <= snap.time + 1e-9) {
      std::vector<double> fx;
      for (const auto& l : loads[next_load].legs) fx.push_back(l.mean_force.x);  // the interval's mean
      ren.add_chart_sample(loads[next_load].time, fx);
      ++next_load;
    }
    ren.upload(pos.data(), key.data(), bonds.data());
    ren.draw(snap.time, float(f), {0, 0, 0});
    ren.read_bottom_up(rgba);
    async.write_bottom_up(rgba);  // the sink's thread flips or converts the rows; rgba comes back reused
  }
  async.finish();
  std::ostringstream done;
  if (one)
    done << "wrote " << target.string() << " (the snapshot at " << times[still] << " s)";
  else
    done << "wrote " << target.string() << " (" << files.size() << " frames at " << fps << " fps)";
  std::cout << done.str() << "\n";
  log << done.str() << "\n";
  return 0;
}

}  // namespace icedem::app
