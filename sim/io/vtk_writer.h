#pragma once
// VTK XML PolyData output for ParaView: ice snapshots (particles as vertices with id,
// velocity, intact-bond count, damage and floe id; bonds as lines with their state), the
// legs as triangle meshes, and a .pvd collection that ParaView opens as a time series.
#include <string>
#include <vector>

#include "sim/core/host_state.h"
#include "sim/core/structure.h"
#include "sim/physics/params.h"

namespace icedem::io {

// Floe of each particle: connected components over bonds that are not broken (union-find),
// labelled as the device labels them (Stepper::floe_labels, sim/render_contract.h): by the
// smallest particle index of the floe.
std::vector<int> floe_ids(const HostState& s);

void write_ice_vtp(const std::string& path, const HostState& s, const physics::BondParams& bp, double time);

struct Mesh {
  std::vector<physics::Vec3> vertices;
  std::vector<int> triangles;  // 3 indices each
  std::vector<int> leg;        // leg of each triangle
};
// Triangle mesh of every member (side and end caps), `segments` around.
Mesh structure_mesh(const Structure& st, int segments = 24);
void write_mesh_vtp(const std::string& path, const Mesh& m);

// The time series ParaView opens: each snapshot as part 0 and, when `legs_file` is given, the
// legs (a fixed mesh) as part 1 at every time, so both show through the whole series.
class PvdWriter {
 public:
  explicit PvdWriter(std::string path, std::string legs_file = "")
      : path_(std::move(path)), legs_(std::move(legs_file)) {}
  void add(double time, const std::string& file);  // rewrites the .pvd each time (always complete)

 private:
  std::string path_, legs_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace icedem::io
