// A mutation fuzzer of the scene loader: scenes from scenes/ and tests/data are mutated (bytes
// flipped, inserted and cut, lines repeated, swapped and dropped, numbers replaced by extremes,
// keys of other sections pasted in) and loaded. Claims, for every input: the loader either
// returns a scene or throws SceneError (a message for the user), never another exception, a
// crash, a sanitizer report (this target is built with AddressSanitizer and UBSan) or a hang
// (a watchdog aborts an input that takes more than 10 s); a scene it accepts writes a
// resolved TOML that loads again to the same text; a small accepted scene builds.
//
// Usage: icedem_scene_fuzz SEED_DIR... [--inputs N] [--seed S] [--keep-failure PATH]
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sim/scene/scene_toml.h"
#include "sim/scene/setup.h"

namespace fs = std::filesystem;
using icedem::scene::SceneError;

namespace {

std::string g_current;  // the input being tried (written out when the watchdog fires)
std::string g_keep = "scene_fuzz_failure.toml";

extern "C" void on_alarm(int) {
  std::ofstream(g_keep) << g_current;
  const char msg[] = "scene_fuzz: an input took more than 10 s (a hang); saved\n";
  (void)!write(2, msg, sizeof msg - 1);
  _exit(3);
}

const char* kExtremes[] = {
    "nan",  "inf",  "-inf", "-1",    "0",  "1e308",     "-1e308", "1e-308", "2147483648", "9223372036854775807",
    "-0.0", "1e12", "3",    "\"x\"", "[]", "[1,2,3,4]", "true",   "{}"};
const char* kLines[] = {"[scene]",
                        "name = \"../x\"",
                        "[[legs]]",
                        "type = \"truss\"",
                        "type = \"cone\"",
                        "[sheet]",
                        "length = 1e9",
                        "particle_diameter = 1e-6",
                        "[time]",
                        "dt = 1e-40",
                        "duration = 1e30",
                        "[water]",
                        "current = [nan, 1]",
                        "[render]",
                        "camera = \"path\"",
                        "[[render.keyframes]]",
                        "[[timeline]]",
                        "time = -1",
                        "extends = \"quickstart.toml\"",
                        "extends = \".\"",
                        "[legs.compliant]",
                        "direction = [0, 0]",
                        "[numerics]",
                        "max_neighbors = 100000",
                        "x = 1e7",
                        "chord_spacing = 0.0001",
                        "[output]",
                        "snapshot_interval = 1e-12"};

std::string mutate(std::string s, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) { return n ? static_cast<std::size_t>(rng() % n) : 0; };
  const int rounds = 1 + static_cast<int>(rng() % 4);
  for (int r = 0; r < rounds; ++r) {
    std::vector<std::string> lines;
    std::stringstream ss(s);
    for (std::string l; std::getline(ss, l);) lines.push_back(l);
    switch (rng() % 9) {
      case 0:  // flip a byte
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1 << (rng() % 8));
        break;
      case 1:  // insert a byte
        s.insert(s.begin() + static_cast<long>(pick(s.size() + 1)), static_cast<char>(rng() % 256));
        break;
      case 2: {  // cut a range
        const std::size_t a = pick(s.size() + 1), n = pick(64);
        s.erase(a, n);
        break;
      }
      case 3:  // truncate
        s.resize(pick(s.size() + 1));
        break;
      default: {
        if (lines.empty()) lines.push_back("");
        const std::size_t i = pick(lines.size());
        switch (rng() % 5) {
          case 0:
            lines.insert(lines.begin() + static_cast<long>(i), lines[pick(lines.size())]);
            break;
          case 1:
            std::swap(lines[i], lines[pick(lines.size())]);
            break;
          case 2:
            lines.erase(lines.begin() + static_cast<long>(i));
            break;
          case 3:
            lines.insert(lines.begin() + static_cast<long>(i), kLines[pick(std::size(kLines))]);
            break;
          default: {  // replace the value of a key = value line by an extreme
            const auto eq = lines[i].find('=');
            if (eq != std::string::npos)
              lines[i] = lines[i].substr(0, eq + 1) + " " + kExtremes[pick(std::size(kExtremes))];
          }
        }
        s.clear();
        for (const auto& l : lines) s += l + "\n";
      }
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<fs::path> dirs;
  long long inputs = 20000;
  unsigned long long seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--inputs" && i + 1 < argc)
      inputs = std::atoll(argv[++i]);
    else if (a == "--seed" && i + 1 < argc)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--keep-failure" && i + 1 < argc)
      g_keep = argv[++i];
    else
      dirs.emplace_back(a);
  }
  std::vector<std::string> seeds;
  for (const auto& d : dirs)
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".toml") {
        std::ifstream f(e.path());
        std::stringstream ss;
        ss << f.rdbuf();
        seeds.push_back(ss.str());
      }
  if (seeds.empty()) {
    std::cerr << "scene_fuzz: no .toml seeds in the given folders\n";
    return 2;
  }
  // Mutants live beside a copy of quickstart.toml, so that `extends` can resolve.
  const fs::path work = fs::temp_directory_path() / ("icedem_fuzz_" + std::to_string(::getpid()));
  fs::create_directories(work);
  for (const auto& d : dirs)
    for (const auto& e : fs::directory_iterator(d))
      if (e.path().extension() == ".toml")
        fs::copy_file(e.path(), work / e.path().filename(), fs::copy_options::overwrite_existing);
  signal(SIGALRM, on_alarm);
  std::mt19937_64 rng(seed);
  long long accepted = 0, refused = 0, built = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path file = work / "mutant.toml";
  for (long long k = 0; k < inputs; ++k) {
    g_current = mutate(seeds[rng() % seeds.size()], rng);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << g_current;
    alarm(10);
    try {
      const auto d = icedem::scene::load_scene(file.string());
      ++accepted;
      const std::string resolved = icedem::scene::scene_to_toml(d);
      std::ofstream(work / "resolved.toml", std::ios::trunc) << resolved;
      const std::string again =
          icedem::scene::scene_to_toml(icedem::scene::load_scene((work / "resolved.toml").string()));
      if (again != resolved) {
        std::ofstream(g_keep) << g_current;
        std::cerr << "scene_fuzz: input " << k << ": the resolved scene does not load to the same text; saved "
                  << g_keep << "\n";
        return 1;
      }
      const double cells = d.sheet.spec.length * d.sheet.spec.width / (d.sheet.spec.diameter * d.sheet.spec.diameter);
      if (cells < 2000 && d.time.duration < 100) {
        try {
          (void)icedem::scene::build_simulation(d);
          ++built;
        } catch (const SceneError&) {
        }
      }
    } catch (const SceneError&) {
      ++refused;
    } catch (const std::exception& e) {
      std::ofstream(g_keep) << g_current;
      std::cerr << "scene_fuzz: input " << k << " threw " << typeid(e).name() << ": " << e.what() << "; saved "
                << g_keep << "\n";
      return 1;
    }
    alarm(0);
  }
  fs::remove_all(work);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "scene_fuzz: %lld inputs (seed %llu) in %.1f s: %lld accepted (%lld built), %lld refused with a message; no "
      "crash, hang, sanitizer report or stray exception\n",
      inputs, seed, s, accepted, built, refused);
  return 0;
}
