#include "sim/io/vtk_writer.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <zlib.h>

#include "sim/render_contract.h"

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
  // Roots are joined under the smaller index, so a root is its floe's smallest index.
  std::vector<int> id(n);
  for (int i = 0; i < n; ++i) id[i] = find(i);
  return id;
}

namespace {
std::ofstream open_tmp(const std::string& path) {
  std::ofstream f(path + ".tmp", std::ios::binary | std::ios::trunc);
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

namespace {

// VTK XML "appended" data, the layout VTK's own writers use: each DataArray in the XML head
// names an offset into one raw block after <AppendedData encoding="raw">_, and each array
// there is zlib-compressed in blocks with a UInt64 header [blocks, block size, last block
// size, compressed size of each block] (vtkZLibDataCompressor).
class Appended {
 public:
  template <class T>
  std::string array(const char* type, const char* name, int components, const std::vector<T>& v, bool field = false) {
    const std::string data(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    std::ostringstream tag;
    tag << "<DataArray type=\"" << type << "\"";
    if (name) tag << " Name=\"" << name << "\"";
    if (components > 1) tag << " NumberOfComponents=\"" << components << "\"";
    if (field) tag << " NumberOfTuples=\"" << v.size() << "\"";  // field data arrays carry their length
    tag << " format=\"appended\" offset=\"" << blob_.size() << "\"/>\n";
    compress(data);
    return tag.str();
  }
  const std::string& blob() const { return blob_; }

 private:
  void compress(const std::string& data) {
    constexpr std::size_t kBlock = 1 << 16;
    const std::size_t blocks = (data.size() + kBlock - 1) / kBlock;
    std::vector<std::uint64_t> head{blocks, kBlock, data.size() % kBlock};
    std::string body;
    for (std::size_t b = 0; b < blocks; ++b) {
      const std::size_t n = std::min(kBlock, data.size() - b * kBlock);
      uLongf out = compressBound(static_cast<uLong>(n));
      std::string c(out, '\0');
      if (compress2(reinterpret_cast<Bytef*>(c.data()), &out, reinterpret_cast<const Bytef*>(data.data() + b * kBlock),
                    static_cast<uLong>(n), 6) != Z_OK)
        throw std::runtime_error("zlib failed to compress a VTK array");
      c.resize(out);
      head.push_back(out);
      body += c;
    }
    blob_.append(reinterpret_cast<const char*>(head.data()), head.size() * sizeof(std::uint64_t));
    blob_ += body;
  }
  std::string blob_;
};

const char* kHead =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
    "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n<PolyData>\n";

void write_appended(const std::string& path, const std::string& xml, const Appended& a) {
  std::ofstream f = open_tmp(path);
  f << kHead << xml << "</PolyData>\n<AppendedData encoding=\"raw\">\n_";
  f.write(a.blob().data(), static_cast<std::streamsize>(a.blob().size()));
  f << "\n</AppendedData>\n</VTKFile>\n";
  commit(f, path);
}

}  // namespace

void write_ice_vtp(const std::string& path, const HostState& s, const physics::BondParams& bp, double time) {
  const std::size_t n = s.size(), nb = s.bonds.size();
  std::vector<std::uint8_t> intact(n, 0);
  std::vector<float> damage(n, 0.f);
  std::vector<float> bond_damage(nb);  // sim/render_contract.h, as the live render codes it
  for (std::size_t k = 0; k < nb; ++k) {
    const auto& st = s.bond_state[k];
    const float d = render_contract::bond_damage(st.status, st.r_max, bp.soft_ratio);
    bond_damage[k] = d;
    for (int p : {s.bonds[k].i, s.bonds[k].j}) {
      if (st.status != physics::kBondBroken) ++intact[p];
      damage[p] = std::max(damage[p], d);
    }
  }
  const std::vector<int> floe = floe_ids(s);
  // Positions and velocities in float (7 digits: 10 um at 100 m, ample for viewing and for
  // floe analysis; the checkpoint keeps the exact state). The point index is the particle's.
  std::vector<float> x(3 * n);
  std::vector<float> v(3 * n);
  // No vertex cells: every particle is an end of some bond line (broken bonds stay listed), and
  // ParaView's Points and Point Gaussian views draw the points; the cells are the bonds alone.
  std::vector<std::int32_t> lconn(2 * nb), loff(nb);
  std::vector<std::int8_t> state(nb);  // 0 intact, 1 softening, 2 broken
  for (std::size_t i = 0; i < n; ++i) {
    x[3 * i] = float(s.x[i].x), x[3 * i + 1] = float(s.x[i].y), x[3 * i + 2] = float(s.x[i].z);
    v[3 * i] = float(s.v[i].x), v[3 * i + 1] = float(s.v[i].y), v[3 * i + 2] = float(s.v[i].z);
  }
  for (std::size_t k = 0; k < nb; ++k) {
    lconn[2 * k] = s.bonds[k].i, lconn[2 * k + 1] = s.bonds[k].j;
    loff[k] = static_cast<std::int32_t>(2 * (k + 1));
    state[k] = static_cast<std::int8_t>(s.bond_state[k].status);
  }
  Appended a;
  std::ostringstream xml;
  xml.precision(17);
  xml << "<FieldData>" << a.array("Float64", "TIME", 1, std::vector<double>{time}, true) << "</FieldData>\n"
      << "<Piece NumberOfPoints=\"" << n << "\" NumberOfLines=\"" << nb << "\">\n"
      << "<Points>" << a.array("Float32", nullptr, 3, x) << "</Points>\n"
      << "<PointData Scalars=\"damage\" Vectors=\"velocity\">\n"
      << a.array("Float32", "velocity", 3, v) << a.array("UInt8", "intact_bonds", 1, intact)
      << a.array("Float32", "damage", 1, damage) << a.array("Int32", "floe", 1, floe)
      << "</PointData>\n<CellData Scalars=\"bond_state\">\n"
      << a.array("Int8", "bond_state", 1, state) << a.array("Float32", "bond_damage", 1, bond_damage) << "</CellData>\n"
      << "<Lines>" << a.array("Int32", "connectivity", 1, lconn) << a.array("Int32", "offsets", 1, loff) << "</Lines>\n"
      << "</Piece>\n";
  write_appended(path, xml.str(), a);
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
  const std::size_t nt = m.triangles.size() / 3;
  std::vector<double> x;
  for (const auto& p : m.vertices) x.insert(x.end(), {p.x, p.y, p.z});
  std::vector<std::int32_t> conn(m.triangles.begin(), m.triangles.end()), off(nt), leg(m.leg.begin(), m.leg.end());
  for (std::size_t t = 0; t < nt; ++t) off[t] = static_cast<std::int32_t>(3 * (t + 1));
  Appended a;
  std::ostringstream xml;
  xml << "<Piece NumberOfPoints=\"" << m.vertices.size() << "\" NumberOfPolys=\"" << nt << "\">\n"
      << "<Points>" << a.array("Float64", nullptr, 3, x) << "</Points>\n"
      << "<CellData Scalars=\"leg\">" << a.array("Int32", "leg", 1, leg) << "</CellData>\n"
      << "<Polys>" << a.array("Int32", "connectivity", 1, conn) << a.array("Int32", "offsets", 1, off) << "</Polys>\n"
      << "</Piece>\n";
  write_appended(path, xml.str(), a);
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
