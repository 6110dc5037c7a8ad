// `icedem sweep`: every combination of the varied keys in a numbered subfolder, and
// sweep.csv with one row of summary statistics per run.
#include "app/sweep.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/ensemble.h"
#include "app/run.h"
#include "app/study.h"
#include "sim/io/run_folder.h"
#include "sim/scene/scene_toml.h"

namespace icedem::app {

namespace fs = std::filesystem;

namespace {
// A varied key and the keys linked to it (--link): value k of each link goes with value k of
// the key, so an axis is one dimension of the cases however many keys move along it.
struct Axis {
  std::string key;
  std::vector<std::string> values;
  std::vector<std::string> spelled;  // the --vary and its --link options as given (for --collect)
  std::vector<std::pair<std::string, std::vector<std::string>>> links;
};

// Values of one --vary: separated by ',' or ';' outside brackets and quotes, so that arrays
// can be varied: water.current=[1,0];[0.5,0.5] (or [1,0],[0.5,0.5]).
std::vector<std::string> split_values(const std::string& list) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  char quote = 0;
  for (char c : list) {
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if (c == ']' || c == '}') {
      --depth;
    } else if ((c == ',' || c == ';') && depth == 0) {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
      continue;
    }
    cur += c;
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

std::pair<std::string, std::vector<std::string>> parse_key_values(const std::string& option, const std::string& v) {
  const auto eq = v.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == v.size())
    throw scene::SceneError(option + " " + v + ": expected key=v1,v2,... e.g. " + option + " sheet.thickness=0.3,0.5");
  auto values = split_values(v.substr(eq + 1));
  if (values.empty()) throw scene::SceneError(option + " " + v + ": no values");
  return {v.substr(0, eq), values};
}

std::vector<Axis> parse_axes(const SweepOptions& o) {
  std::vector<Axis> axes;
  std::vector<std::string> seen;
  const auto once = [&seen](const std::string& option, const std::string& key) {
    if (std::find(seen.begin(), seen.end(), key) != seen.end())
      throw scene::SceneError(option + " " + key + ": the key is varied twice (one --vary or --link a key)");
    seen.push_back(key);
  };
  for (const auto& v : o.vary) {
    auto [key, values] = parse_key_values("--vary", v);
    once("--vary", key);
    axes.push_back({key, values, {"--vary " + shell_word(v)}, {}});
  }
  if (o.link.size() != o.link_axis.size())
    throw scene::SceneError("--link: every --link follows the --vary whose values it moves with");
  for (std::size_t i = 0; i < o.link.size(); ++i) {
    auto [key, values] = parse_key_values("--link", o.link[i]);
    once("--link", key);
    Axis& a = axes.at(o.link_axis[i]);
    if (values.size() != a.values.size())
      throw scene::SceneError("--link " + o.link[i] + ": " + std::to_string(values.size()) +
                              " values, but the --vary before it (" + a.key + ") has " +
                              std::to_string(a.values.size()) + ": one value for each of its values");
    a.links.emplace_back(key, values);
    a.spelled.push_back("--link " + shell_word(o.link[i]));
  }
  return axes;
}

std::string case_name(std::size_t i) {
  char b[16];
  std::snprintf(b, sizeof b, "%03zu", i);
  return b;
}

// A number of summary.json for a CSV cell: empty when absent or null.
std::string cell(const nlohmann::json& j) { return j.is_null() ? "" : j.dump(); }

// Status of a case folder: ok (summary.json), interrupted (a checkpoint, no summary),
// failed (a run that stopped), missing (nothing run).
std::string case_status(const fs::path& dir) {
  if (fs::exists(dir / "summary.json")) return "ok";
  if (!fs::exists(dir / "resolved.toml")) return "missing";
  std::ifstream log(dir / "log.txt");
  for (std::string line; std::getline(log, line);)
    if (line.find("simulation stopped") != std::string::npos) return "failed";
  return fs::exists(dir / "checkpoint.bin") ? "interrupted" : "failed";
}
}  // namespace

int run_sweep(const SweepOptions& o) {
  const auto axes = parse_axes(o);
  if (axes.empty()) throw scene::SceneError("icedem sweep needs at least one --vary key=v1,v2,...");
  std::size_t total = 1;
  for (const auto& a : axes) {
    total *= a.values.size();
    if (total > 100000) throw scene::SceneError("--vary: more than 100,000 cases");
  }
  std::vector<std::vector<std::string>> cases;  // the --set list of each case
  for (std::size_t i = 0; i < total; ++i) {
    // The last axis varies fastest; the sets follow the axes' order (the columns of sweep.csv).
    std::vector<std::size_t> pick(axes.size());
    std::size_t r = i;
    for (std::size_t a = axes.size(); a-- > 0;) {
      pick[a] = r % axes[a].values.size();
      r /= axes[a].values.size();
    }
    std::vector<std::string> sets = o.sets;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      sets.push_back(axes[a].key + "=" + axes[a].values[pick[a]]);
      for (const auto& [key, values] : axes[a].links) sets.push_back(key + "=" + values[pick[a]]);
    }
    // Validate every case before running any, so a typo fails at once.
    const scene::SceneDesc d = scene::load_scene(o.scene, sets);
    (void)d;
    cases.push_back(sets);
  }
  const scene::SceneDesc base = scene::load_scene(o.scene, o.sets);
  const bool study = o.members >= 2;
  if (study && o.emit_slurm)
    throw scene::SceneError(
        "--emit-slurm with --members: a study's cases are ensembles; submit one `icedem run --members` job per case "
        "(each continues its own folder when requeued), then gather them with --collect");
  // The columns: each axis' key, then its linked keys (the order of each case's sets).
  std::vector<std::string> keys;
  std::vector<bool> linked;
  for (const auto& a : axes) {
    keys.push_back(a.key);
    linked.push_back(false);
    for (const auto& l : a.links) {
      keys.push_back(l.first);
      linked.push_back(true);
    }
  }
  if (study) {
    if (factors_follow(keys, linked))
      std::cout << "note: the strength factors are linked to the varied keys (--link): each case takes the "
                   "factors given for it\n";
    else
      for (const auto& k : keys)
        if (changes_calibration(k))
          std::cout << "note: " << k
                    << " enters the bond calibration; every case keeps the scene's strength factors (study.json "
                       "says so; icedem calibrate SCENE --set "
                    << k << "=VALUE gives each value's, which --link ice.tensile_factor=... and the others carry)\n";
  }
  const fs::path out = o.out.empty() ? fs::path("out") / (base.name + "-sweep") : fs::path(o.out);
  if (o.collect) {
    if (!fs::is_directory(out) || !fs::exists(out / io::marker_name(io::FolderKind::kSweep))) {
      std::cerr << "icedem sweep --collect: " << out.string() << " is not a sweep folder (no "
                << io::marker_name(io::FolderKind::kSweep) << "); give the --out of the sweep\n";
      return 2;
    }
  } else {
    const std::string refuse = io::why_not_writable(out, io::FolderKind::kSweep, o.force);
    if (!refuse.empty()) {
      std::cerr << "icedem sweep: --out " << refuse << "\n";
      return 2;
    }
    if (fs::exists(out)) io::clear_outputs(out, io::FolderKind::kSweep);
    io::create_folder(out, io::FolderKind::kSweep, o.scene);
  }
  if (o.emit_slurm) {
    // Absolute paths throughout: the script runs from wherever sbatch was called, on any node.
    const fs::path aout = fs::absolute(out).lexically_normal();
    const std::string ascene = fs::absolute(o.scene).lexically_normal().string();
    std::ostringstream cases_txt;
    for (const auto& sets : cases) {
      for (std::size_t k = o.sets.size(); k < sets.size(); ++k)
        cases_txt << (k > o.sets.size() ? " " : "") << "--set " << shell_word(sets[k]);
      cases_txt << "\n";
    }
    io::write_file_atomic(out / "cases.txt", cases_txt.str());
    // Slurm opens each task's log before the task starts: the case folders exist beforehand.
    for (std::size_t i = 0; i < total; ++i)
      if (!fs::exists(aout / case_name(i) / io::marker_name(io::FolderKind::kRun)))
        io::create_folder(aout / case_name(i), io::FolderKind::kRun, ascene);
    std::string collect = shell_word(icedem_path()) + " sweep " + shell_word(ascene);
    for (const auto& a : axes)
      for (const auto& w : a.spelled) collect += " " + w;
    for (const auto& st : o.sets) collect += " --set " + shell_word(st);
    collect += " --collect --out " + shell_word(aout.string());
    std::ostringstream s;
    s << "#!/bin/bash\n#SBATCH --job-name=" << base.name << "-sweep\n#SBATCH --array=0-" << total - 1
      << "\n#SBATCH --gres=gpu:1\n#SBATCH --requeue\n#SBATCH --signal=B:TERM@120\n"
      << "#SBATCH --output=" << (aout / "%3a" / "slurm-%A_%a.out").string() << "\n"
      << "# One icedem run per array task, in " << aout.string() << "/NNN (NNN = the task id).\n"
      << "# Checkpoints every output.checkpoint_wall_interval s of wall time and at SIGTERM (sent 120 s\n"
      << "# before the time limit); a requeued task resumes from its checkpoint.\n"
      << "# Afterwards, gather the table with:\n#   " << collect << "\n"
      << "set -euo pipefail\n"
      << "icedem=" << shell_word(icedem_path()) << "\n"
      << "scene=" << shell_word(ascene) << "\n"
      << "task=${SLURM_ARRAY_TASK_ID:?not run as a Slurm array task}\n"
      << "dir=" << shell_word(aout.string()) << "/$(printf %03d \"$task\")\n"
      << "case \"$task\" in\n";
    for (std::size_t i = 0; i < total; ++i) {
      s << "  " << i << ") set --";
      for (std::size_t k = 0; k < cases[i].size(); ++k) s << " --set " << shell_word(cases[i][k]);
      s << " ;;\n";
    }
    s << "  *) echo \"sweep.slurm: no case $task (0-" << total - 1 << ")\" >&2; exit 2 ;;\nesac\n"
      << "if [ -s \"$dir/summary.json\" ]; then echo \"case $task already finished in $dir\"; exit 0; fi\n"
      << "if [ -s \"$dir/checkpoint.bin\" ]; then exec \"$icedem\" run --resume \"$dir\" --backend " << o.backend
      << "; fi\n"
      << "# --force replaces only icedem's own files in this case folder (never the Slurm log).\n"
      << "exec \"$icedem\" run \"$scene\" \"$@\"";
    if (o.duration > 0) s << " --duration " << o.duration;
    s << " --backend " << o.backend << " --out \"$dir\" --force\n";
    io::write_file_atomic(out / "sweep.slurm", s.str());
    fs::permissions(out / "sweep.slurm", fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
    std::cout << "wrote " << (out / "sweep.slurm").string() << " (" << total << " array tasks) and "
              << (out / "cases.txt").string() << "; submit with: sbatch " << (aout / "sweep.slurm").string()
              << "\nthen collect with: " << collect << "\n";
    return 0;
  }
  int failures = 0;
  for (std::size_t i = 0; i < total && !o.collect; ++i) {
    RunOptions r;
    r.scene = o.scene;
    r.sets = cases[i];
    r.out = (out / case_name(i)).string();
    r.backend = o.backend;
    r.duration = o.duration;
    r.force = true;  // a case folder of this sweep (made by icedem; nothing else is touched)
    std::cout << "sweep case " << i + 1 << "/" << total << ":";
    for (std::size_t k = o.sets.size(); k < cases[i].size(); ++k) std::cout << " " << cases[i][k];
    std::cout << "\n";
    int rc = 1;
    try {
      if (study) {
        EnsembleOptions e;
        e.run = r;
        e.members = o.members;
        e.parallel = o.parallel;
        e.seed = o.seed;
        rc = run_ensemble(e);
      } else {
        rc = run_scene(r);
      }
    } catch (const std::exception& e) {
      std::cerr << "icedem: sweep case " << case_name(i) << ": " << e.what() << "\n";
    }
    if (rc != 0) {
      ++failures;
      std::cerr << "icedem: sweep case " << case_name(i) << " failed with exit code " << rc << "\n";
    }
  }
  if (study) {
    std::vector<StudyCase> sc;
    for (std::size_t i = 0; i < total; ++i) {
      StudyCase c{(out / case_name(i)).string(), {}};
      for (std::size_t k = o.sets.size(); k < cases[i].size(); ++k)
        c.values.push_back(cases[i][k].substr(cases[i][k].find('=') + 1));
      sc.push_back(c);
    }
    std::vector<std::string> legs, not_ok, notes;
    for (const auto& l : base.structure.legs) legs.push_back(l.name);
    if (const int rc = write_study(out, keys, linked, sc, legs, not_ok, notes); rc != 0) return rc;
    for (const auto& n : notes) std::cout << "note: " << n << "\n";
    std::cout << "study: " << total << " cases of " << o.members << " members, " << total - not_ok.size()
              << " complete";
    if (!o.collect) std::cout << ", " << failures << " failed to run";
    std::cout << "; tables in " << (out / "study.csv").string() << " and study.json, charts study-*.png\n";
    if (!not_ok.empty()) {
      std::string list;
      for (const auto& c : not_ok) list += (list.empty() ? "" : ", ") + c;
      std::cerr << "icedem sweep: " << not_ok.size() << " of " << total << " cases are incomplete: " << list << "\n";
      return 1;
    }
    return failures ? 1 : 0;
  }
  // sweep.csv: the varied values, then the summary statistics of each run.
  std::ostringstream csv;
  csv << "case";
  for (const auto& k : keys) csv << "," << k;
  csv << ",status,particles,broken_bonds,wall_s,particle_steps_per_s,base_shear_max_N,base_shear_mean_N,"
         "overturning_max_Nm";
  for (const auto& l : base.structure.legs)
    csv << "," << l.name << "_Fx_max_N," << l.name << "_Fx_mean_N," << l.name << "_Fx_std_N," << l.name << "_Fy_max_N,"
        << l.name << "_Fx_period_s";
  csv << "\n";
  std::vector<std::string> not_ok;
  for (std::size_t i = 0; i < total; ++i) {
    csv << case_name(i);
    for (std::size_t k = o.sets.size(); k < cases[i].size(); ++k) {
      csv << "," << csv_cell(cases[i][k].substr(cases[i][k].find('=') + 1));
    }
    const fs::path dir = out / case_name(i);
    const std::string status = case_status(dir);
    if (status != "ok") {
      csv << "," << status << "\n";
      not_ok.push_back(case_name(i) + " (" + status + ")");
      continue;
    }
    std::ifstream f(dir / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(f, nullptr, false);
    if (j.is_discarded() || !j.contains("legs")) {
      csv << ",unreadable\n";
      not_ok.push_back(case_name(i) + " (summary.json unreadable)");
      continue;
    }
    csv << ",ok," << cell(j["particles"]) << "," << cell(j["broken_bonds"]) << "," << cell(j["wall_s"]) << ","
        << cell(j["particle_steps_per_s"]) << "," << cell(j["base_shear_N"]["max"]) << ","
        << cell(j["base_shear_N"]["mean"]) << "," << cell(j["overturning_moment_Nm"]["max"]);
    for (const auto& l : j["legs"])
      csv << "," << cell(l["Fx_N"]["max"]) << "," << cell(l["Fx_N"]["mean"]) << "," << cell(l["Fx_N"]["std"]) << ","
          << cell(l["Fy_N"]["max"]) << "," << cell(l["Fx_N"]["period_events_s"]);
    csv << "\n";
  }
  try {
    io::write_file_atomic(out / "sweep.csv", csv.str());
  } catch (const fs::filesystem_error& e) {
    std::cerr << "icedem sweep: cannot write the table " << (out / "sweep.csv").string() << ": " << e.code().message()
              << "\n";
    return 2;
  }
  const std::size_t ok = total - not_ok.size();
  std::cout << "sweep: " << total << " cases, " << ok << " ok";
  if (!o.collect) std::cout << ", " << failures << " failed to run";
  std::cout << "; table in " << (out / "sweep.csv").string() << "\n";
  if (!not_ok.empty()) {
    std::string list;
    for (const auto& c : not_ok) list += (list.empty() ? "" : ", ") + c;
    std::cerr << "icedem sweep: " << not_ok.size() << " of " << total << " cases have no results: " << list << "\n";
    return 1;
  }
  return failures ? 1 : 0;
}

}  // namespace icedem::app
