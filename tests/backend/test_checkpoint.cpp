// Claims: a run stopped at a checkpoint and resumed is bit-identical to an uninterrupted one,
// its leg's load samples among the bits (a compliant leg, and a rigid one with the fused kick);
// the checkpoint holds the stepper's bond pairs as they are (particles, rest length, strength);
// a corrupt, truncated or foreign checkpoint is refused with a message; the background writer
// writes the state it was handed while the stepper moves on, and reports a failed write.
#include <gtest/gtest.h>

#include "tests/support/fixtures.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "sim/backend/stepper.h"
#include "sim/core/bench_sheet.h"
#include "sim/io/checkpoint.h"

using namespace icedem;

namespace {
class CheckpointTest : public test_support::BackendSuite {
 protected:
  void SetUp() override {
    test_support::BackendSuite::SetUp();
    if (IsSkipped()) return;
    dir_ = std::filesystem::temp_directory_path() / ("icedem_ckpt_" + GetParam() + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
};

StepperOptions with_leg(const BenchSheet& b, bool compliant = true) {
  StepperOptions o;
  LegSpec leg;
  leg.cylinder = {1.0, -5.0, 5.0};
  // Touching the reach of the edge that the outer bands drive into it: bonded to the middle
  // band, the edge advances some 7 mm in the 1000 steps (the rigid leg: 42 of its 142 samples
  // loaded).
  double reach = 0;
  for (const auto& x : b.state.x) reach = std::max(reach, x.x);
  leg.x = reach + 0.5 * b.spec.diameter + 0.5 * leg.cylinder.diameter;
  leg.y = 0.15 * b.spec.width;
  if (compliant) leg.compliant = {true, 1.0e4, 1.0e6, 0.05, {1, 0, 0}};
  add_leg(o.structure, leg);
  o.sample_every = 7;
  return o;
}

// 1000 steps straight vs 537 + checkpoint + 463 (the checkpoint falls between status checks,
// with a check pending): the same particles, bonds and load samples, bit for bit.
void expect_resume_bit_identical(Backend backend, const BenchSheet& b, const StepperOptions& o,
                                 const std::filesystem::path& dir) {
  auto straight = make_stepper(backend, b.state, b.params, o);
  straight->step(1000);
  HostState a = b.state;
  straight->download(a);
  const auto loads_a = straight->take_load_samples();
  ASSERT_GT(loads_a.size(), 100u);
  const auto loaded =
      std::count_if(loads_a.begin(), loads_a.end(), [](const LoadSample& l) { return l.legs[0].force.x != 0; });
  ASSERT_GT(loaded, 10) << "the ice must reach the leg for its loads to be compared";

  auto first = make_stepper(backend, b.state, b.params, o);
  first->step(537);
  auto loads_b = first->take_load_samples();
  const std::string path = (dir / "state.ckpt").string();
  io::write_checkpoint(path, first->snapshot(), 1234u);
  first.reset();

  const StepperSnapshot snap = io::read_checkpoint(path, 1234u);
  ASSERT_EQ(snap.state.bonds.size(), b.state.bonds.size());
  for (std::size_t k = 0; k < b.state.bonds.size(); ++k) {
    const BondPair &x = snap.state.bonds[k], &y = b.state.bonds[k];
    ASSERT_TRUE(x.i == y.i && x.j == y.j && x.rest == y.rest && x.strength == y.strength) << "bond pair " << k;
  }
  HostState s = b.state;  // bonds from the scene, state from the checkpoint
#define ICEDEM_TAKE(name, T, init, use, rw, doc) s.name = snap.state.name;
  ICEDEM_PARTICLE_FIELDS(ICEDEM_TAKE)
#undef ICEDEM_TAKE
  s.bond_state = snap.state.bond_state;
  StepperOptions o2 = o;
  o2.resume = &snap;
  auto second = make_stepper(backend, s, b.params, o2);
  EXPECT_EQ(second->list_stats().steps, 537);
  second->step(463);
  HostState c = b.state;
  second->download(c);
  const auto more = second->take_load_samples();
  loads_b.insert(loads_b.end(), more.begin(), more.end());

  ASSERT_EQ(a.size(), c.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::memcmp(&a.x[i], &c.x[i], sizeof(a.x[i])), 0) << "position of particle " << i;
    ASSERT_EQ(std::memcmp(&a.v[i], &c.v[i], sizeof(a.v[i])), 0) << "velocity of particle " << i;
    ASSERT_EQ(std::memcmp(&a.w[i], &c.w[i], sizeof(a.w[i])), 0) << "spin of particle " << i;
  }
  for (std::size_t k = 0; k < a.bond_state.size(); ++k)
    ASSERT_EQ(std::memcmp(&a.bond_state[k], &c.bond_state[k], sizeof(physics::BondState)), 0) << "bond " << k;
  ASSERT_EQ(loads_a.size(), loads_b.size());
  for (std::size_t k = 0; k < loads_a.size(); ++k) {
    ASSERT_EQ(loads_a[k].legs[0].force.x, loads_b[k].legs[0].force.x) << "load sample " << k;
    ASSERT_EQ(loads_a[k].legs[0].max_force.x, loads_b[k].legs[0].max_force.x) << "load sample " << k;
    ASSERT_EQ(loads_a[k].legs[0].offset.x, loads_b[k].legs[0].offset.x) << "leg displacement " << k;
  }
}
}  // namespace

// A torn sheet hitting a compliant leg.
TEST_P(CheckpointTest, ResumedRunIsBitIdentical) {
  const BenchSheet b = make_bench_sheet(3000);
  expect_resume_bit_identical(backend_, b, with_leg(b), dir_);
}

// The same sheet on a rigid leg, with recomputed shares and the kick fused into the force
// pass: each pass runs the last pass's leg step beside its particles, the two passes' loads
// in the two halves of the sums (Structures::defers).
TEST_P(CheckpointTest, ResumedRunIsBitIdenticalWithARigidLegAndTheFusedKick) {
  BenchSheet b = make_bench_sheet(3000);
  b.params.bond_shares = physics::kSharesRecomputed;
  b.params.fused_kick = true;
  expect_resume_bit_identical(backend_, b, with_leg(b, false), dir_);
}

TEST_P(CheckpointTest, CorruptTruncatedOrForeignCheckpointRefused) {
  BenchSheet b = make_bench_sheet(500);
  auto st = make_stepper(backend_, b.state, b.params);
  st->step(20);
  const std::string path = (dir_ / "state.ckpt").string();
  io::write_checkpoint(path, st->snapshot(), 77u);
  EXPECT_NO_THROW(io::read_checkpoint(path, 77u));
  auto expect_refused = [&](const std::string& what) {
    try {
      io::read_checkpoint(path, 77u);
      ADD_FAILURE() << "accepted a " << what << " checkpoint";
    } catch (const io::CheckpointError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  EXPECT_THROW(io::read_checkpoint(path, 78u), io::CheckpointError);  // another scene
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(1000);
    const char bad = 0x5a;
    f.write(&bad, 1);
  }
  expect_refused("corrupt");
  std::filesystem::resize_file(path, 500);
  expect_refused("truncated");
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << "not a checkpoint at all";
  }
  expect_refused("foreign");
}

// The run's checkpoints are written on a thread of their own (io::CheckpointWriter): the file
// holds the state handed over, not the one the stepper has moved on to meanwhile, with its
// record; a write that fails (its folder gone) is thrown by wait() naming the file, and the
// checkpoint written before it is still whole.
TEST_P(CheckpointTest, BackgroundWriterWritesTheStateItWasHandedAndReportsAFailedWrite) {
  BenchSheet b = make_bench_sheet(500);
  auto st = make_stepper(backend_, b.state, b.params);
  st->step(20);
  HostState at20 = b.state;
  st->download(at20);
  const std::string path = (dir_ / "state.ckpt").string();
  {
    io::CheckpointWriter w;
    w.write(path, st->snapshot(), 77u, "the record");
    st->step(30);  // while the file is written
    w.wait();
  }
  std::string record;
  const StepperSnapshot snap = io::read_checkpoint(path, 77u, &record);
  EXPECT_EQ(record, "the record");
  EXPECT_EQ(snap.steps, 20);
  ASSERT_EQ(snap.state.x.size(), at20.x.size());
  for (std::size_t i = 0; i < at20.x.size(); ++i)
    ASSERT_EQ(std::memcmp(&snap.state.x[i], &at20.x[i], sizeof(at20.x[i])), 0) << "position of particle " << i;

  const std::string lost = (dir_ / "gone" / "state.ckpt").string();
  io::CheckpointWriter w;
  w.write(lost, st->snapshot(), 77u, {});
  try {
    w.wait();
    ADD_FAILURE() << "a write into a missing folder was not reported";
  } catch (const io::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(lost), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(w.wait()) << "an error is reported once";
  EXPECT_EQ(io::read_checkpoint(path, 77u).steps, 20) << "the earlier checkpoint is gone or changed";
}

INSTANTIATE_TEST_SUITE_P(Backends, CheckpointTest, ::testing::Values("cpu", "cuda"),
                         [](const auto& info) { return info.param; });
