// VTK output read back by the project's own reader (sim/io/vtk_reader): the binary appended,
// zlib-compressed files carry the state as written (positions and velocities to float
// precision, bond states, damage and floes exactly), the legs' mesh, and the .pvd its parts.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "sim/core/sheet_builder.h"
#include "sim/core/structure.h"
#include "sim/io/vtk_reader.h"
#include "sim/io/vtk_writer.h"
#include "sim/physics/bond_law.h"

namespace icedem {
namespace {

namespace fs = std::filesystem;

TEST(VtkIo, IceSnapshotRoundTripsThroughTheReader) {
  SheetSpec spec;
  spec.length = 3.0;
  spec.width = 2.0;
  spec.thickness = 0.5;
  spec.diameter = 0.25;
  spec.origin = {100.0, -1.0, 0.0};  // far from the origin: float positions keep about 1e-5 m
  HostState s;
  build_sheet(spec, s);
  ASSERT_GT(s.bonds.size(), 100u);
  for (std::size_t i = 0; i < s.size(); ++i) s.v[i] = {0.1 * i, -0.2, 1e-3 * i};
  s.bond_state[3].status = physics::kBondBroken;
  s.bond_state[7].status = physics::kBondSoftening;
  s.bond_state[7].r_max = 1.25;
  physics::BondParams bp{};
  bp.soft_ratio = 1.5;
  const fs::path dir = fs::temp_directory_path() / ("icedem_vtk_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const double t = 0.25002471411993741;
  io::write_ice_vtp((dir / "ice.vtp").string(), s, bp, t);
  const io::VtpData d = io::read_vtp((dir / "ice.vtp").string());
  ASSERT_EQ(d.points, s.size());
  EXPECT_EQ(d.lines, s.bonds.size());
  EXPECT_EQ(d.field.at("TIME").at(0), t);  // the time to the last bit
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(d.coords[3 * i], s.x[i].x, 1e-5);
    EXPECT_NEAR(d.coords[3 * i + 2], s.x[i].z, 1e-5);
    EXPECT_FLOAT_EQ(d.point.at("velocity")[3 * i], static_cast<float>(s.v[i].x));
  }
  const auto& state = d.cell.at("bond_state");
  ASSERT_EQ(state.size(), s.bonds.size());  // one cell a bond
  EXPECT_EQ(d.verts, 0u);
  EXPECT_EQ(state[0], 0.0);  // intact
  EXPECT_EQ(state[3], 2.0);  // broken
  EXPECT_EQ(state[7], 1.0);  // softening
  EXPECT_EQ(d.line_connectivity[6], s.bonds[3].i);
  EXPECT_EQ(d.line_connectivity[7], s.bonds[3].j);
  const std::vector<int> floe = io::floe_ids(s);
  for (std::size_t i = 0; i < s.size(); ++i) ASSERT_EQ(d.point.at("floe")[i], floe[i]);
  // Damage of a particle of the softening bond: (r_max - 1) / (soft_ratio - 1) = 0.5 at least.
  EXPECT_GE(d.point.at("damage")[s.bonds[7].i], 0.5f - 1e-6);
  fs::remove_all(dir);
}

TEST(VtkIo, LegsMeshAndCollectionRoundTrip) {
  Structure st;
  LegSpec leg;
  leg.name = "a";
  leg.type = LegSpec::Type::kCylinder;
  leg.cylinder.diameter = 2.0;
  add_leg(st, leg);
  const io::Mesh m = io::structure_mesh(st, 12);
  const fs::path dir = fs::temp_directory_path() / ("icedem_vtm_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  io::write_mesh_vtp((dir / "legs.vtp").string(), m);
  const io::VtpData d = io::read_vtp((dir / "legs.vtp").string());
  EXPECT_EQ(d.points, m.vertices.size());
  EXPECT_EQ(d.polys, m.triangles.size() / 3);
  EXPECT_EQ(d.cell.at("leg").size(), m.leg.size());
  io::PvdWriter pvd((dir / "ice.pvd").string(), "legs.vtp");
  pvd.add(0.0, "ice_000000.vtp");
  pvd.add(0.10005039187950511, "ice_000001.vtp");
  const auto e = io::read_pvd((dir / "ice.pvd").string());
  ASSERT_EQ(e.size(), 4u);  // each time: the ice (part 0) and the legs (part 1)
  EXPECT_EQ(e[2].time, 0.10005039187950511);
  EXPECT_EQ(e[2].part, 0);
  EXPECT_EQ(e[3].part, 1);
  EXPECT_EQ(e[3].file, "legs.vtp");
  fs::remove_all(dir);
}

TEST(VtkIo, TruncatedFileIsRefusedWithItsName) {
  SheetSpec spec;
  spec.length = 2.0;
  spec.width = 2.0;
  spec.thickness = 0.25;
  spec.diameter = 0.25;
  HostState s;
  build_sheet(spec, s);
  const fs::path f = fs::temp_directory_path() / ("icedem_trunc_" + std::to_string(::getpid()) + ".vtp");
  io::write_ice_vtp(f.string(), s, physics::BondParams{}, 0.0);
  fs::resize_file(f, fs::file_size(f) / 2);
  try {
    io::read_vtp(f.string());
    FAIL() << "a truncated snapshot was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(f.filename().string()), std::string::npos) << e.what();
  }
  fs::remove(f);
}

}  // namespace
}  // namespace icedem
