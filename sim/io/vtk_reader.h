#pragma once
// Reads back the VTK XML PolyData files icedem writes (binary appended, zlib-compressed, and the
// ASCII form of earlier versions): the field data, the point coordinates, and each named point
// and cell array, as doubles. For `icedem render` and the tests.
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace icedem::io {

struct VtpData {
  std::size_t points = 0, verts = 0, lines = 0, polys = 0;
  std::vector<double> coords;                                     // 3 per point
  std::map<std::string, std::vector<double>> field, point, cell;  // by array name
  std::map<std::string, int> components;                          // of the point and cell arrays
  std::vector<double> line_connectivity;
};

// Throws std::runtime_error naming the file and what is wrong.
VtpData read_vtp(const std::string& path);

// The entries of a .pvd collection: time, part and file (relative to the .pvd's folder).
struct PvdEntry {
  double time = 0;
  int part = 0;
  std::string file;
};
std::vector<PvdEntry> read_pvd(const std::string& path);

}  // namespace icedem::io
