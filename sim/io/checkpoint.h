#pragma once
// Checkpoint files: a format version, the checksum of the scene they belong to, the stepper's
// complete state, and a CRC-32 of it all. Written to a temporary file and renamed, so a
// checkpoint is either complete or absent.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "sim/backend/stepper.h"

namespace icedem::io {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr std::uint32_t kCheckpointVersion = 2;

std::uint32_t crc32_of(const std::string& text);

void write_checkpoint(const std::string& path, const StepperSnapshot& s, std::uint32_t scene_crc);
// Throws CheckpointError naming the file and what is wrong (truncated, corrupt, another
// version, another scene).
StepperSnapshot read_checkpoint(const std::string& path, std::uint32_t scene_crc);

}  // namespace icedem::io
