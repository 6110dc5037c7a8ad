#include "sim/io/run_folder.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

namespace icedem::io {

namespace fs = std::filesystem;

namespace {

// The files icedem writes at the top of a run folder, and its folders with their files.
const std::vector<const char*> kRunFiles = {
    ".icedem-run",  "resolved.toml",  "loads.csv",        "loads.png",    "loads.png.gp",  "loads.png.err",
    "summary.json", "summary-*.json", "log.txt",          "floes.csv",    "jam.csv",       "checkpoint.bin",
    "*.tmp",        "video.mp4",      "video_from_*.mp4", "render_*.mp4", "shielding.csv", "shielding.json"};
// (A scheduler's log, slurm-*.out, is not icedem's: it stays.)
const std::vector<const char*> kRunDirs = {"vtk", "frames", "video_from_*", "render_*_frames"};
const std::vector<const char*> kRunDirFiles = {"ice_*.vtp", "ice_*.vtm", "legs.vtp", "ice.pvd", "*.tmp", "frame_*.png"};
const std::vector<const char*> kSweepFiles = {".icedem-sweep",  "sweep.csv",      "cases.txt",  "sweep.slurm",
                                              "*.tmp",          "study.csv",      "study.json", "study-*.png",
                                              "study-*.png.gp", "study-*.png.err"};
const std::vector<const char*> kEnsembleFiles = {".icedem-ensemble", "ensemble.json", "ensemble.csv", "members.csv",
                                                 "resolved.toml",    "member-*.txt",  "*.tmp"};

bool matches(const std::string& name, const std::vector<const char*>& patterns) {
  for (const char* p : patterns)
    if (fnmatch(p, name.c_str(), 0) == 0) return true;
  return false;
}

// Removes the entries of `dir` matching `patterns`; the rest are added to `kept` as prefix/name.
void remove_matching(const fs::path& dir, const std::vector<const char*>& patterns, const std::string& prefix,
                     std::vector<std::string>& kept) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (!e.is_directory() && matches(name, patterns))
      fs::remove(e.path());
    else
      kept.push_back(prefix + name);
  }
}

bool same_or_above(const fs::path& a, const fs::path& b) {
  // a == b or a is an ancestor of b (both canonical).
  auto ai = a.begin(), bi = b.begin();
  for (; ai != a.end(); ++ai, ++bi)
    if (bi == b.end() || *ai != *bi) return false;
  return true;
}

}  // namespace

const char* marker_name(FolderKind k) {
  return k == FolderKind::kRun ? ".icedem-run" : k == FolderKind::kSweep ? ".icedem-sweep" : ".icedem-ensemble";
}

std::string check_folder_name(const std::string& n) {
  if (n.empty()) return "must not be empty (it names the run folder)";
  if (n.size() > 100) return "must be at most 100 characters (it names the run folder)";
  if (n[0] == '.') return "must not start with '.' (it names the run folder; '..' would leave the output root)";
  for (char c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.'))
      return std::string("may hold only letters, digits, '-', '_' and '.' (it names the run folder), not '") + c + "'";
  return "";
}

std::string folder_name_from(const std::string& stem) {
  std::string s;
  for (char c : stem) s += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' ? c : '_';
  while (!s.empty() && s[0] == '.') s.erase(0, 1);
  if (s.size() > 100) s.resize(100);
  return s.empty() ? "scene" : s;
}

std::string why_not_writable(const fs::path& dir, FolderKind k, bool force) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (ec || !fs::exists(st)) return "";
  const std::string what = k == FolderKind::kRun ? "run" : k == FolderKind::kSweep ? "sweep" : "ensemble";
  if (fs::is_symlink(st)) return dir.string() + " is a symbolic link, not a " + what + " folder icedem made";
  if (!fs::is_directory(st)) return dir.string() + " is a file, not a " + what + " folder; choose another --out";
  const fs::path canon = fs::weakly_canonical(dir, ec);
  const fs::path cwd = fs::current_path(ec);
  if (canon == canon.root_path()) return dir.string() + " is the root of the file system; choose another --out";
  if (const char* home = std::getenv("HOME"); home && *home && canon == fs::weakly_canonical(home, ec))
    return dir.string() + " is the home folder; choose another --out";
  if (!cwd.empty() && same_or_above(canon, cwd))
    return dir.string() + " is the current folder or one above it; choose another --out";
  if (fs::is_empty(dir, ec)) return "";
  const bool ours = fs::exists(dir / marker_name(k), ec);
  if (!ours)
    return dir.string() + " exists and was not made by icedem (it has no " + marker_name(k) +
           " marker), so icedem will not write into it, even with --force; choose another --out";
  // A folder made ready but not yet run in (a Slurm array's case folder: the marker and the
  // scheduler's log) may be used as it is.
  bool results = false;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name != marker_name(k) && fnmatch("slurm-*.out", name.c_str(), 0) != 0) results = true;
  }
  if (results && !force) return dir.string() + " holds an earlier " + what + "; use --force to replace it";
  return "";
}

std::vector<std::string> clear_outputs(const fs::path& dir, FolderKind k) {
  std::vector<std::string> kept;
  if (k != FolderKind::kRun) {  // a sweep's cases or an ensemble's members, and its own files
    const std::vector<const char*>& own = k == FolderKind::kSweep ? kSweepFiles : kEnsembleFiles;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (e.is_directory() && fs::exists(e.path() / marker_name(FolderKind::kRun))) {
        for (const auto& in : clear_outputs(e.path(), FolderKind::kRun)) kept.push_back(name + "/" + in);
        if (fs::is_empty(e.path())) fs::remove(e.path());
      } else if (k == FolderKind::kSweep && e.is_directory() &&
                 fs::exists(e.path() / marker_name(FolderKind::kEnsemble))) {  // a study's case
        for (const auto& in : clear_outputs(e.path(), FolderKind::kEnsemble)) kept.push_back(name + "/" + in);
        if (fs::is_empty(e.path())) fs::remove(e.path());
      } else if (!e.is_directory() && matches(name, own)) {
        fs::remove(e.path());
      } else {
        kept.push_back(name);
      }
    }
    return kept;
  }
  std::vector<std::string> top;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && !e.is_symlink() && matches(name, kRunDirs)) {
      remove_matching(e.path(), kRunDirFiles, name + "/", kept);
      if (fs::is_empty(e.path())) fs::remove(e.path());
    } else if (!e.is_directory() && matches(name, kRunFiles) && name != marker_name(k)) {
      fs::remove(e.path());
    } else if (name != marker_name(k)) {
      kept.push_back(name);
    }
  }
  return kept;  // the marker stays: the folder is still icedem's
}

void create_folder(const fs::path& dir, FolderKind k, const std::string& scene_path) {
  fs::create_directories(dir);
  std::error_code ec;
  const fs::path scene = scene_path.empty() ? fs::path() : fs::absolute(scene_path, ec);
  std::ostringstream m;
  m << "# This folder was made by icedem " << ICEDEM_VERSION << "; `--force` replaces only folders holding this file.\n"
    << "scene = " << scene.string() << "\n";
  write_file_atomic(dir / marker_name(k), m.str());
}

std::string marker_scene(const fs::path& dir, FolderKind k) {
  std::ifstream f(dir / marker_name(k));
  for (std::string line; std::getline(f, line);)
    if (line.rfind("scene = ", 0) == 0) return line.substr(8);
  return "";
}

void write_file_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw fs::filesystem_error("cannot write", tmp, std::error_code(errno, std::generic_category()));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      throw fs::filesystem_error("cannot write", tmp, std::error_code(e, std::generic_category()));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
    throw fs::filesystem_error("cannot write", tmp, std::error_code(errno, std::generic_category()));
  fs::rename(tmp, path);
}

}  // namespace icedem::io
