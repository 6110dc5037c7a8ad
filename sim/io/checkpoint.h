#pragma once
// Checkpoint files: a format version, the checksum of the scene they belong to, the stepper's
// complete state, and a CRC-32 of it all. Written to a temporary file and renamed, so a
// checkpoint is either complete or absent.
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sim/backend/stepper.h"

namespace icedem::io {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// 4: edge_normal carries the particle's share of its band's stiffness, and the bond and contact
// laws changed (bond damping, compression by contact, clipped contacts): a version-3 state
// would go on under other physics. 5: the running load interval (per-step means and extremes)
// is part of the state, and the record's samples carry it. 6: each particle's crushed depth and
// the crushing its last force pass asked for (the contacts' crushing limit). 7: the bond pairs
// (a run's bonds may be more than its scene's: a keel frozen where it settled). 8: no
// orientation, and a bond's two peak mode ratios are one (the larger, which alone the law reads).
// 9: the particle that moved fastest after the ramp, and its reading.
constexpr std::uint32_t kCheckpointVersion = 9;

std::uint32_t crc32_of(const std::string& text);

// `record`: the run's own record up to this state (its load samples and jam counts at full
// precision, see RunRecord), stored after the stepper's state under the same CRC. The file is
// written beside its place, flushed to disk and renamed: a kill at any moment leaves the
// previous checkpoint or the new one, never a part.
void write_checkpoint(const std::string& path, const StepperSnapshot& s, std::uint32_t scene_crc,
                      const std::string& record = {});
// Checkpoints written on a thread of their own, one at a time, so that the run steps on while
// a state of some hundred megabytes is encoded, checksummed and flushed to disk (about 0.9 s
// of the truss run's wall each, on the run's thread, 2026-12-24). write() takes the state
// already copied off the stepper and returns once the previous write is done; a failed write
// is thrown by the next write() or by wait(), as CheckpointError, so a run stops on it at its
// next checkpoint or at its end, and the file on disk is the previous checkpoint, whole.
class CheckpointWriter {
 public:
  CheckpointWriter() = default;
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;
  // Waits for a write under way; an error not yet thrown is written to stderr.
  ~CheckpointWriter();
  void write(std::string path, StepperSnapshot s, std::uint32_t scene_crc, std::string record);
  // Returns when the last checkpoint handed over is on disk; throws its error.
  void wait();

 private:
  std::thread thread_;
  std::exception_ptr error_;
};

// Throws CheckpointError naming the file and what is wrong (truncated, corrupt, another
// version, another scene).
StepperSnapshot read_checkpoint(const std::string& path, std::uint32_t scene_crc, std::string* record = nullptr);

// What a run has measured so far, carried in its checkpoints so that a resumed run's
// statistics use the same numbers as an uninterrupted one (not the CSV's 9 digits).
struct RunRecord {
  std::vector<LoadSample> loads;
  std::vector<JamStats> jams;
};
std::string encode_record(const RunRecord& r);
// Throws CheckpointError on a malformed record.
RunRecord decode_record(const std::string& bytes, const std::string& file);

}  // namespace icedem::io
