#pragma once
// The folders icedem makes for runs and sweeps. Each gets a marker file at creation
// (`.icedem-run`, `.icedem-sweep`); `--force` replaces only a folder that holds its marker, and
// then removes only the files icedem writes there (by name), never anything else.
#include <filesystem>
#include <string>
#include <vector>

namespace icedem::io {

enum class FolderKind { kRun, kSweep, kEnsemble };

const char* marker_name(FolderKind k);  // ".icedem-run", ".icedem-sweep" or ".icedem-ensemble"

// Characters allowed in a run folder's name (scene.name): letters, digits, '-', '_', '.', not
// starting with '.', 1..100 characters. Returns "" or the reason the name is refused.
std::string check_folder_name(const std::string& name);
// A file stem made into such a name (other characters become '_'; empty becomes "scene").
std::string folder_name_from(const std::string& stem);

// Why `dir` may not be written as a new folder of kind `k` (empty: it may, because it does not
// exist or is an empty folder). `force`: a folder of that kind (with its marker) may be replaced.
// Refused always: a path that is not a folder (a file, a device, a FIFO), the file system's
// root, the home folder, the current folder or any folder above it.
std::string why_not_writable(const std::filesystem::path& dir, FolderKind k, bool force);

// Removes what icedem writes in a folder of kind `k` (and in a sweep's case folders); keeps
// anything else and returns those entries (relative names), so the caller can say so.
std::vector<std::string> clear_outputs(const std::filesystem::path& dir, FolderKind k);

// Creates `dir` (and its parents) with the marker, which records the icedem version and the
// scene file (absolute path) the folder was made from.
void create_folder(const std::filesystem::path& dir, FolderKind k, const std::string& scene_path);
// The scene file recorded in `dir`'s marker ("" when there is none).
std::string marker_scene(const std::filesystem::path& dir, FolderKind k);

// Writes `text` to `path` atomically: a temporary file beside it, flushed to disk (fsync), then
// renamed over it. Throws std::filesystem::filesystem_error naming the path on failure.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);

}  // namespace icedem::io
