#include "app/ensemble.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "sim/backend/device_memory.h"
#include "sim/io/run_folder.h"
#include "sim/io/run_output.h"
#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

extern char** environ;

namespace icedem::app {

namespace fs = std::filesystem;
using nlohmann::json;

double student_t975(int dof) {
  static const double t[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                               2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                               2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return NAN;
  if (dof <= 30) return t[dof - 1];
  // Beyond the table: linear in 1/dof through t(30) = 2.042, t(60) = 2.000, t(120) = 1.980, 1.960.
  const double x = 1.0 / dof;
  if (dof <= 60) return 2.000 + (2.042 - 2.000) * (x - 1.0 / 60) / (1.0 / 30 - 1.0 / 60);
  if (dof <= 120) return 1.980 + (2.000 - 1.980) * (x - 1.0 / 120) / (1.0 / 60 - 1.0 / 120);
  return 1.960 + (1.980 - 1.960) * x / (1.0 / 120);
}

Spread spread(const std::vector<double>& v) {
  Spread s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / s.n;
  if (s.n < 2) {
    s.ci_low = s.ci_high = NAN;
    return s;
  }
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / (s.n - 1));
  const double half = student_t975(s.n - 1) * s.std / std::sqrt(double(s.n));
  s.ci_low = s.mean - half;
  s.ci_high = s.mean + half;
  return s;
}

namespace {

std::string member_name(int k) {
  char b[16];
  std::snprintf(b, sizeof b, "%03d", k);
  return b;
}

std::string number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

volatile sig_atomic_t g_stop = 0;
void on_signal(int sig) { g_stop = sig; }

// The last line a member wrote (its progress), or "".
std::string last_line(const fs::path& f) {
  std::ifstream in(f);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// The headline quantities of one member's summary.json: name -> value (absent when null).
std::map<std::string, double> headline(const json& j, std::string& front) {
  std::map<std::string, double> q;
  auto put = [&](const std::string& name, const json& v) {
    if (v.is_number()) q[name] = v.get<double>();
  };
  auto at = [](const json& o, std::initializer_list<const char*> path) -> json {
    const json* p = &o;
    for (const char* k : path) {
      if (!p->is_object() || !p->contains(k)) return nullptr;
      p = &(*p)[k];
    }
    return *p;
  };
  if (j.contains("legs"))
    for (const auto& l : j["legs"]) {
      const std::string n = l.value("name", "leg");
      put(n + "_Fx_max_N", at(l, {"Fx_N", "max"}));
      put(n + "_Fx_mean_N", at(l, {"Fx_N", "mean"}));
      put(n + "_Fx_p99_N", at(l, {"Fx_N", "p99"}));
      put(n + "_Fh_max_N", at(l, {"F_horizontal_N", "max"}));
      put(n + "_Fh_mean_N", at(l, {"F_horizontal_N", "mean"}));
      put(n + "_Fx_period_events_s", at(l, {"Fx_N", "period_events_s"}));
    }
  put("base_shear_max_N", at(j, {"base_shear_N", "max"}));
  put("base_shear_mean_N", at(j, {"base_shear_N", "mean"}));
  put("base_shear_p99_N", at(j, {"base_shear_N", "p99"}));
  put("base_shear_period_events_s", at(j, {"base_shear_N", "period_events_s"}));
  put("overturning_max_Nm", at(j, {"overturning_moment_Nm", "max"}));
  put("overturning_mean_Nm", at(j, {"overturning_moment_Nm", "mean"}));
  put("overturning_p99_Nm", at(j, {"overturning_moment_Nm", "p99"}));
  put("breaking_length_m", at(j, {"floes", "along_mean_m"}));
  front = at(j, {"rear_over_front", "front"}).is_string() ? at(j, {"rear_over_front", "front"}).get<std::string>() : "";
  if (j.contains("rear_over_front"))
    for (const auto& r : j["rear_over_front"]["legs"]) {
      const std::string n = r.value("leg", "leg");
      put(n + "_max_Fx_over_front", r["max_Fx_over_front"]);
      put(n + "_mean_Fx_over_front", r["mean_Fx_over_front"]);
    }
  put("max_particle_speed_after_ramp_m_s", at(j, {"physical_sanity", "max_particle_speed_after_ramp_m_s"}));
  put("max_height_above_waterline_m", at(j, {"physical_sanity", "max_height_above_waterline_m"}));
  return q;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

int collect_ensemble(const std::string& dir_s) {
  const fs::path dir(dir_s);
  if (!fs::exists(dir / io::marker_name(io::FolderKind::kEnsemble))) {
    std::cerr << "icedem: " << dir.string() << " is not an ensemble folder (no "
              << io::marker_name(io::FolderKind::kEnsemble) << ")\n";
    return 2;
  }
  // members.csv: member, offset_along_m, offset_across_m (written before the members ran).
  std::vector<std::string> names;
  std::map<std::string, std::pair<std::string, std::string>> offsets;
  bool floes_vary = false;  // a broken ice field: each member's floes drawn from its own seed
  {
    std::ifstream in(dir / "members.csv");
    if (!in) {
      std::cerr << "icedem: " << (dir / "members.csv").string() << ": missing (the ensemble's member list)\n";
      return 2;
    }
    std::string line;
    std::getline(in, line);
    floes_vary = line.find(",floe_seed") != std::string::npos;
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string m, a, c;
      std::getline(ss, m, ',');
      std::getline(ss, a, ',');
      std::getline(ss, c, ',');
      if (m.empty()) continue;
      names.push_back(m);
      offsets[m] = {a, c};
    }
  }
  std::vector<std::map<std::string, double>> values;
  std::vector<std::string> ok, failed, fronts;
  std::vector<std::string> order;  // quantity names in first-seen order
  for (const auto& m : names) {
    std::ifstream f(dir / m / "summary.json");
    const json j = f ? json::parse(f, nullptr, false) : json();
    if (!f || j.is_discarded()) {
      failed.push_back(m);
      continue;
    }
    std::string front;
    auto q = headline(j, front);
    for (const auto& [k, v] : q)
      if (std::find(order.begin(), order.end(), k) == order.end()) order.push_back(k);
    values.push_back(std::move(q));
    ok.push_back(m);
    fronts.push_back(front);
  }
  json quantities = json::object();
  std::ostringstream table;
  for (const auto& name : order) {
    std::vector<double> v;
    json per = json::array();
    for (const auto& q : values) {
      const auto it = q.find(name);
      if (it != q.end()) v.push_back(it->second);
      per.push_back(it != q.end() ? json(it->second) : json(nullptr));
    }
    const Spread s = spread(v);
    quantities[name] = {{"n", s.n},
                        {"mean", s.mean},
                        {"std", s.n >= 2 ? json(s.std) : json(nullptr)},
                        {"ci95_of_mean", {number_or_null(s.ci_low), number_or_null(s.ci_high)}},
                        {"min", s.min},
                        {"max", s.max},
                        {"members", per}};
    char line[256];
    if (s.n >= 2)
      std::snprintf(line, sizeof line, "  %-40s %12.5g +- %-10.3g (95%% CI of the mean, n = %d; members %.5g - %.5g)\n",
                    name.c_str(), s.mean, 0.5 * (s.ci_high - s.ci_low), s.n, s.min, s.max);
    else
      std::snprintf(line, sizeof line, "  %-40s %12.5g (n = %d: no interval)\n", name.c_str(), s.mean, s.n);
    table << line;
  }
  std::vector<std::string> distinct_fronts = fronts;
  std::sort(distinct_fronts.begin(), distinct_fronts.end());
  distinct_fronts.erase(std::unique(distinct_fronts.begin(), distinct_fronts.end()), distinct_fronts.end());
  json e = {
      {"members", names.size()},
      {"members_ok", ok},
      {"members_without_summary", failed},
      {"perturbation",
       std::string("each member's ice lattice moved by sheet.offset_along in (-D, 0] and sheet.offset_across "
                   "in [-sqrt(3) D / 2, sqrt(3) D / 2), uniform (one period of the packing)") +
           (floes_vary ? "; the floes of member k drawn with sheet.floes.seed = the scene's seed + k (members.csv)"
                       : "") +
           "; nothing else differs"},
      {"interval", "95% confidence interval of the ensemble mean: mean +- t_0.975(n - 1) std / sqrt(n)"},
      {"front_legs", distinct_fronts},
      {"quantities", quantities}};
  if (distinct_fronts.size() > 1)
    e["front_legs_note"] = "the members' front legs (first contact) differ; each ratio is to its member's front leg";
  // ensemble.csv: one row per member, then mean, std and the interval's ends.
  std::ostringstream csv;
  csv << "member,offset_along_m,offset_across_m,front_leg";
  for (const auto& n : order) csv << "," << n;
  csv << "\n";
  for (std::size_t k = 0; k < ok.size(); ++k) {
    csv << ok[k] << "," << offsets[ok[k]].first << "," << offsets[ok[k]].second << "," << fronts[k];
    for (const auto& n : order) {
      const auto it = values[k].find(n);
      csv << ",";
      if (it != values[k].end()) csv << number(it->second);
    }
    csv << "\n";
  }
  for (const char* row : {"mean", "std", "ci95_low", "ci95_high"}) {
    csv << row << ",,,";
    for (const auto& n : order) {
      const json& q = quantities[n];
      const std::string r = row;
      const json v = r == "mean" ? q["mean"] : r == "std" ? q["std"] : q["ci95_of_mean"][r == "ci95_low" ? 0 : 1];
      csv << "," << (v.is_number() ? number(v.get<double>()) : "");
    }
    csv << "\n";
  }
  io::write_file_atomic(dir / "ensemble.json", e.dump(2) + "\n");
  io::write_file_atomic(dir / "ensemble.csv", csv.str());
  std::cout << "ensemble: " << ok.size() << " of " << names.size() << " members with results\n"
            << table.str() << "results in " << (dir / "ensemble.json").string() << " and "
            << (dir / "ensemble.csv").string() << "\n";
  if (!failed.empty()) {
    std::string list;
    for (const auto& m : failed) list += (list.empty() ? "" : ", ") + m;
    std::cerr << "icedem: ensemble members without results: " << list << " (see member-NNN.txt)\n";
    return 1;
  }
  return 0;
}

int run_ensemble(const EnsembleOptions& o) {
  const RunOptions& r = o.run;
  if (o.members < 2) {
    std::cerr << "icedem run: --members " << o.members << ": an ensemble needs at least 2 members\n";
    return 2;
  }
  if (!r.resume.empty()) {
    std::cerr << "icedem run: --members starts new members; continue one with icedem run --resume ENSEMBLE/NNN, "
                 "then icedem summary ENSEMBLE\n";
    return 2;
  }
  const scene::SceneDesc d = scene::load_scene(r.scene, r.sets);  // a bad scene fails here, before any folder
  const fs::path out = r.out.empty() ? fs::path("out") / (d.name + "-ensemble") : fs::path(r.out);
  // Members at once: one by default on either backend. The cpu backend's OpenMP threads
  // already use every core; on one GPU the members' processes share it by time slices (no
  // MPS), and two JZ20-2 members at once ran at 0.88 times the throughput of one after the
  // other (H100, docs/performance.md, "Ensemble members at once"). A larger --parallel on a
  // GPU is checked against its free memory (each member is its own process and CUDA context).
  int parallel = o.parallel > 0 ? o.parallel : 1;
  const Backend b = parse_backend(r.backend);
  const bool gpu = b == Backend::kCuda || (b == Backend::kAuto && cuda_available());
  if (gpu && parallel > 1) {
    std::size_t free_b = 0, total_b = 0;
    if (cuda_memory(free_b, total_b)) {
      const scene::Simulation sim = scene::build_simulation(d);
      const double need =
          double(estimate_device_bytes(expected_sizes(sim.state.size(), sim.state.bonds.size(), sim.params,
                                                      d.structure))) +
          0.5e9;  // a context's own memory
      const int fits = std::max(1, static_cast<int>(0.9 * double(free_b) / need));
      if (parallel > fits) {
        std::cerr << "icedem run: --parallel " << parallel << ": the GPU's free memory ("
                  << number(1e-9 * double(free_b)) << " GB) holds " << fits << " member(s) of about "
                  << number(1e-9 * need) << " GB each\n";
        return 2;
      }
    }
  }
  parallel = std::min(parallel, o.members);
  // The perturbation: the lattice moved within one period of the packing (uniform).
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double D = d.sheet.spec.diameter;
  std::ostringstream members_csv;
  // A broken ice field also draws each member's floes anew: seed = the scene's + k.
  const bool floes = d.sheet.floes.enabled;
  members_csv << "member,offset_along_m,offset_across_m" << (floes ? ",floe_seed" : "") << "\n";
  std::vector<std::pair<double, double>> offset(o.members);
  for (int k = 0; k < o.members; ++k) {
    // along in (-D, 0] (upstream), across in [-sqrt(3) D / 2, sqrt(3) D / 2).
    offset[k] = {-unit(rng) * D, (unit(rng) - 0.5) * std::sqrt(3.0) * D};
    members_csv << member_name(k) << "," << number(offset[k].first) << "," << number(offset[k].second);
    if (floes) members_csv << "," << d.sheet.floes.seed + k;
    members_csv << "\n";
  }
  // The ensemble's scene as run (with --duration), to know an ensemble to continue.
  scene::SceneDesc as_run = d;
  if (r.duration > 0) as_run.time.duration = r.duration;
  const std::string resolved = scene::scene_to_toml(as_run);
  auto read_text = [](const fs::path& f) {
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    return in ? ss.str() : std::string();
  };
  // The same command again on its own ensemble folder continues it: finished members stay,
  // interrupted ones resume, missing ones run. Anything else needs a new folder or --force.
  const bool continuing = !r.force && fs::exists(out / io::marker_name(io::FolderKind::kEnsemble)) &&
                          read_text(out / "members.csv") == members_csv.str() &&
                          read_text(out / "resolved.toml") == resolved;
  if (!continuing) {
    if (!r.force && fs::exists(out / io::marker_name(io::FolderKind::kEnsemble))) {
      std::cerr << "icedem run: --out " << out.string()
                << " holds an ensemble of other members or another scene (--members, --seed, --set, --duration "
                   "differ); use --force to replace it\n";
      return 2;
    }
    const std::string refuse = io::why_not_writable(out, io::FolderKind::kEnsemble, r.force);
    if (!refuse.empty()) {
      std::cerr << "icedem run: --out " << refuse << "\n";
      return 2;
    }
    if (fs::exists(out)) io::clear_outputs(out, io::FolderKind::kEnsemble);
    io::create_folder(out, io::FolderKind::kEnsemble, r.scene);
    io::write_file_atomic(out / "members.csv", members_csv.str());
    io::write_file_atomic(out / "resolved.toml", resolved);
  }

  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::cout << (continuing ? "continuing the ensemble of " : "ensemble of ") << o.members << " members of " << r.scene
            << " in " << out.string() << ", " << parallel << " at once (seed " << o.seed << ")\n";
  struct Child {
    pid_t pid;
    int member;
    std::chrono::steady_clock::time_point start;
  };
  std::vector<Child> running;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  struct sigaction old_int {
  }, old_term{};
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  const std::string self = icedem_path();
  int next = 0;
  auto launch = [&](int k) {
    const fs::path dir = out / member_name(k);
    std::vector<std::string> args = {self, "run"};
    const bool resume = continuing && fs::exists(dir / "checkpoint.bin");
    if (resume) {
      args.insert(args.end(), {"--resume", dir.string(), "--backend", r.backend});
    } else {
      args.push_back(r.scene);
      for (const auto& s : r.sets) args.insert(args.end(), {"--set", s});
      args.insert(args.end(),
                  {"--set", "sheet.offset_along=" + number(offset[k].first), "--set",
                   "sheet.offset_across=" + number(offset[k].second), "--out", dir.string(), "--backend", r.backend});
      if (floes) args.insert(args.end(), {"--set", "sheet.floes.seed=" + std::to_string(d.sheet.floes.seed + k)});
      if (r.duration > 0) args.insert(args.end(), {"--duration", number(r.duration)});
      if (!r.only_leg.empty()) args.insert(args.end(), {"--only-leg", r.only_leg});
      if (r.lead > 0) args.insert(args.end(), {"--lead", number(r.lead)});
      if (fs::exists(dir / io::marker_name(io::FolderKind::kRun))) args.push_back("--force");  // a failed member
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The environment, with the cores shared out among the members on the cpu backend.
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e)
      if (std::string(*e).rfind("OMP_NUM_THREADS=", 0) != 0 || (gpu || parallel == 1)) env.emplace_back(*e);
    if (!gpu && parallel > 1) env.push_back("OMP_NUM_THREADS=" + std::to_string(std::max(1u, cores / parallel)));
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    const std::string log = (out / ("member-" + member_name(k) + ".txt")).string();
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(),
                                     O_WRONLY | O_CREAT | (continuing ? O_APPEND : O_TRUNC), 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    pid_t pid = 0;
    // /proc/self/exe: this very binary, even when a rebuild has replaced its file meanwhile.
    const int err = posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&fa);
    if (err != 0) throw std::runtime_error("cannot start ensemble member " + member_name(k) + ": " + strerror(err));
    running.push_back({pid, k, std::chrono::steady_clock::now()});
    std::cout << "member " << member_name(k) << (resume ? " resumed" : " started") << " (offset " << offset[k].first
              << ", " << offset[k].second << " m; output in " << log << ")\n"
              << std::flush;
  };
  auto last_report = std::chrono::steady_clock::now();
  bool forwarded = false;
  // Once stopped, no member is launched: the loop waits only for the running ones.
  while ((!g_stop && next < o.members) || !running.empty()) {
    while (!g_stop && next < o.members && static_cast<int>(running.size()) < parallel) {
      const int k = next++;
      if (continuing && fs::exists(out / member_name(k) / "summary.json")) {
        std::cout << "member " << member_name(k) << " already done\n";
        continue;
      }
      launch(k);
    }
    if (g_stop && !forwarded) {
      // A terminal's SIGINT reaches the members too; a scheduler's SIGTERM only this process.
      for (const auto& c : running) kill(c.pid, SIGTERM);
      forwarded = true;
      std::cout << "ensemble: stopping; the running members write their checkpoints\n" << std::flush;
    }
    for (auto it = running.begin(); it != running.end();) {
      int status = 0;
      const pid_t w = waitpid(it->pid, &status, WNOHANG);
      if (w == it->pid) {
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->start).count();
        std::cout << "member " << member_name(it->member) << (code == 0 ? " done" : " failed") << " (exit " << code
                  << ") after " << io::format_duration(s) << "\n"
                  << std::flush;
        it = running.erase(it);
      } else {
        ++it;
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (!running.empty() && now - last_report > std::chrono::seconds(10)) {
      for (const auto& c : running)
        std::cout << "member " << member_name(c.member) << ": "
                  << last_line(out / ("member-" + member_name(c.member) + ".txt")) << "\n";
      std::cout << std::flush;
      last_report = now;
    }
    if (!running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (g_stop) {
    std::cerr << "icedem: ensemble interrupted; the same command again continues it (finished members stay, "
                 "interrupted ones resume from their checkpoints)\n";
    collect_ensemble(out.string());
    return 130;
  }
  return collect_ensemble(out.string());
}

}  // namespace icedem::app
