#include "app/rerender.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "render/egl_context.h"
#include "sim/render_contract.h"
#include "render/frame_sink.h"
#include "render/renderer.h"
#include "sim/io/run_output.h"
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
  if (o.width > 0) r.width = o.width;
  if (o.height > 0) r.height = o.height;
  if (r.width % 2 || r.height % 2) {
    std::cerr << "icedem render: width and height must be even\n";
    return 2;
  }
  std::vector<std::string> files;
  try {
    for (const auto& e : io::read_pvd(pvd.string()))
      if (e.part == 0) files.push_back((dir / "vtk" / e.file).string());  // part 1: the legs
  } catch (const std::runtime_error& e) {
    std::cerr << "icedem render: " << e.what() << "\n";
    return 2;
  }
  if (files.empty()) {
    std::cerr << "icedem render: " << pvd.string() << " lists no snapshots\n";
    return 2;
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
  std::cout << "rendering " << files.size() << " snapshots on " << ctx.description() << ", " << ren.samples()
            << " sample(s) a pixel\n";
  const std::string name = "render_" + r.camera + "_" + r.color;
  std::unique_ptr<render::FrameSink> sink =
      r.format == "png" ? render::make_png_sink((dir / (name + "_frames")).string(), r.width, r.height)
                        : render::make_mp4_sink((dir / (name + ".mp4")).string(), r.width, r.height, fps, r.crf);
  render::AsyncSink async(std::move(sink));
  std::vector<LoadSample> loads;
  if (fs::exists(dir / "loads.csv")) loads = io::read_loads((dir / "loads.csv").string(), d.structure.legs);
  std::size_t next_load = 0;
  std::vector<float> pos(4 * s0.size()), key(s0.size()), bonds(s0.bonds.size(), 0.f);
  std::vector<std::uint8_t> rgb;
  for (std::size_t f = 0; f < files.size(); ++f) {
    const Snapshot snap = read_snapshot(files[f]);
    if (snap.x.size() != 3 * s0.size() || snap.bond_state.size() != s0.bonds.size())
      throw std::runtime_error(files[f] + ": particle or bond count differs from the scene");
    if (f == 0)
      for (std::size_t k = 0; k < s0.bonds.size(); ++k)
        if (snap.lines[2 * k] != s0.bonds[k].i || snap.lines[2 * k + 1] != s0.bonds[k].j)
          throw std::runtime_error(files[f] + ": bond " + std::to_string(k) +
                                   " joins other particles than the scene's");
    for (std::size_t i = 0; i < s0.size(); ++i) {
      for (int c = 0; c < 3; ++c)
        pos[4 * i + c] = float(snap.x[3 * i + c] - (c == 0 ? origin.x : c == 1 ? origin.y : origin.z));
      pos[4 * i + 3] = float(0.5 * sp.diameter);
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
    ren.read(rgb);
    async.write(rgb);
  }
  async.finish();
  std::cout << "wrote " << (dir / (r.format == "png" ? name + "_frames" : name + ".mp4")).string() << " ("
            << files.size() << " frames at " << fps << " fps)\n";
  return 0;
}

}  // namespace icedem::app
