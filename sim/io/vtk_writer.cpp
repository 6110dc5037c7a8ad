#include "sim/io/vtk_writer.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <stdexcept>

namespace icedem::io {

std::vector<int> floe_ids(const HostState& s) {
  const int n = static_cast<int>(s.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    if (s.bond_state[k].status == physics::kBondBroken) continue;
    const int a = find(s.bonds[k].i), b = find(s.bonds[k].j);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  std::vector<int> id(n, -1), label(n, -1);
  int next = 0;
  for (int i = 0; i < n; ++i) {
    const int r = find(i);
    if (label[r] < 0) label[r] = next++;
    id[i] = label[r];
  }
  return id;
}

namespace {
std::ofstream open_tmp(const std::string& path) {
  std::ofstream f(path + ".tmp");
  if (!f) throw std::runtime_error("cannot write " + path);
  f.precision(9);
  return f;
}
void commit(std::ofstream& f, const std::string& path) {
  f.close();
  if (!f) throw std::runtime_error("writing " + path + " failed");
  std::filesystem::rename(path + ".tmp", path);
}
}  // namespace

void write_ice_vtp(const std::string& path, const HostState& s, const physics::BondParams& bp, double time) {
  const std::size_t n = s.size(), nb = s.bonds.size();
  std::vector<int> intact(n, 0);
  std::vector<float> damage(n, 0.f);
  const double span = bp.soft_ratio - 1.0;
  for (std::size_t k = 0; k < nb; ++k) {
    const auto& st = s.bond_state[k];
    const float d = st.status == physics::kBondBroken
                        ? 1.f
                        : static_cast<float>(std::max(0.0, (std::max(st.rn_max, st.rs_max) - 1.0) / span));
    for (int p : {s.bonds[k].i, s.bonds[k].j}) {
      if (st.status != physics::kBondBroken) ++intact[p];
      damage[p] = std::max(damage[p], d);
    }
  }
  const std::vector<int> floe = floe_ids(s);
  std::ofstream f = open_tmp(path);
  f << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
    << "<PolyData>\n<FieldData><DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">"
    << time << "</DataArray></FieldData>\n"
    << "<Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"" << n << "\" NumberOfLines=\"" << nb << "\">\n"
    << "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& x : s.x) f << x.x << " " << x.y << " " << x.z << "\n";
  f << "</DataArray></Points>\n<PointData Scalars=\"damage\" Vectors=\"velocity\">\n"
    << "<DataArray type=\"Int32\" Name=\"id\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) f << i << "\n";
  f << "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& v : s.v) f << v.x << " " << v.y << " " << v.z << "\n";
  f << "</DataArray>\n<DataArray type=\"Int32\" Name=\"intact_bonds\" format=\"ascii\">\n";
  for (int c : intact) f << c << "\n";
  f << "</DataArray>\n<DataArray type=\"Float32\" Name=\"damage\" format=\"ascii\">\n";
  for (float d : damage) f << d << "\n";
  f << "</DataArray>\n<DataArray type=\"Int32\" Name=\"floe\" format=\"ascii\">\n";
  for (int c : floe) f << c << "\n";
  f << "</DataArray>\n</PointData>\n<CellData Scalars=\"bond_state\">\n"
    << "<DataArray type=\"Int32\" Name=\"bond_state\" format=\"ascii\">\n";
  // Verts first (state -1: a particle, not a bond), then the bonds (0 intact, 1 softening, 2 broken).
  for (std::size_t i = 0; i < n; ++i) f << "-1\n";
  for (const auto& b : s.bond_state) f << static_cast<int>(b.status) << "\n";
  f << "</DataArray>\n</CellData>\n<Verts>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) f << i << "\n";
  f << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) f << i + 1 << "\n";
  f << "</DataArray>\n</Verts>\n<Lines>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& b : s.bonds) f << b.i << " " << b.j << "\n";
  f << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < nb; ++k) f << 2 * (k + 1) << "\n";
  f << "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  commit(f, path);
}

Mesh structure_mesh(const Structure& st, int seg) {
  Mesh m;
  for (const auto& mem : st.members) {
    const physics::Vec3 ax = mem.b - mem.a;
    const double len = physics::norm(ax);
    const physics::Vec3 e = (1.0 / len) * ax;
    physics::Vec3 u = physics::cross(e, std::abs(e.z) < 0.9 ? physics::Vec3{0, 0, 1} : physics::Vec3{1, 0, 0});
    u = (1.0 / physics::norm(u)) * u;
    const physics::Vec3 v = physics::cross(e, u);
    const int base = static_cast<int>(m.vertices.size());
    for (int k = 0; k < seg; ++k) {
      const double a = 2 * M_PI * k / seg;
      const physics::Vec3 d = std::cos(a) * u + std::sin(a) * v;
      m.vertices.push_back(mem.a + mem.r0 * d);
      m.vertices.push_back(mem.b + mem.r1 * d);
    }
    m.vertices.push_back(mem.a);
    m.vertices.push_back(mem.b);
    const int ca = base + 2 * seg, cb = ca + 1;
    auto tri = [&](int a, int b, int c) {
      m.triangles.insert(m.triangles.end(), {a, b, c});
      m.leg.push_back(mem.leg);
    };
    for (int k = 0; k < seg; ++k) {
      const int k1 = (k + 1) % seg;
      const int a0 = base + 2 * k, b0 = a0 + 1, a1 = base + 2 * k1, b1 = a1 + 1;
      tri(a0, a1, b1);
      tri(a0, b1, b0);
      tri(ca, a1, a0);
      tri(cb, b0, b1);
    }
  }
  return m;
}

void write_mesh_vtp(const std::string& path, const Mesh& m) {
  std::ofstream f = open_tmp(path);
  const std::size_t nt = m.triangles.size() / 3;
  f << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n<PolyData>\n"
    << "<Piece NumberOfPoints=\"" << m.vertices.size() << "\" NumberOfPolys=\"" << nt << "\">\n"
    << "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& x : m.vertices) f << x.x << " " << x.y << " " << x.z << "\n";
  f << "</DataArray></Points>\n<CellData Scalars=\"leg\">\n<DataArray type=\"Int32\" Name=\"leg\" format=\"ascii\">\n";
  for (int l : m.leg) f << l << "\n";
  f << "</DataArray>\n</CellData>\n<Polys>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t)
    f << m.triangles[3 * t] << " " << m.triangles[3 * t + 1] << " " << m.triangles[3 * t + 2] << "\n";
  f << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t t = 0; t < nt; ++t) f << 3 * (t + 1) << "\n";
  f << "</DataArray>\n</Polys>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  commit(f, path);
}

void PvdWriter::add(double time, const std::string& file) {
  entries_.emplace_back(time, file);
  std::ofstream f = open_tmp(path_);
  f << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n<Collection>\n";
  f.precision(17);  // the snapshot's own time, as it is in the file
  for (const auto& [t, name] : entries_) {
    f << "  <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" name=\"ice\" file=\"" << name << "\"/>\n";
    if (!legs_.empty())
      f << "  <DataSet timestep=\"" << t << "\" group=\"\" part=\"1\" name=\"legs\" file=\"" << legs_ << "\"/>\n";
  }
  f << "</Collection>\n</VTKFile>\n";
  commit(f, path_);
}

}  // namespace icedem::io
