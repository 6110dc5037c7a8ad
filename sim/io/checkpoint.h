#pragma once
// Checkpoint files: a format version, the checksum of the scene they belong to, the stepper's
// complete state, and a CRC-32 of it all. Written to a temporary file and renamed, so a
// checkpoint is either complete or absent.
#include <cstdint>
#include <stdexcept>
#include <string>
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
