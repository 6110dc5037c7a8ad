#include "sim/io/checkpoint.h"

#include <pthread.h>
#include <zlib.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <type_traits>
#include <utility>
#include <vector>

#include "sim/io/run_folder.h"

namespace icedem::io {
namespace {

constexpr char kMagic[8] = {'I', 'C', 'E', 'D', 'E', 'M', 'C', 'K'};

class Writer {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    buf.insert(buf.end(), p, p + sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    const char* p = reinterpret_cast<const char*>(v.data());
    buf.insert(buf.end(), p, p + v.size() * sizeof(T));
  }
  std::vector<char> buf;
};

class Reader {
 public:
  Reader(const char* p, std::size_t n, const std::string& file) : p_(p), n_(n), file_(file) {}
  template <class T>
  void pod(T& v) {
    need(sizeof(T));
    std::memcpy(&v, p_ + at_, sizeof(T));
    at_ += sizeof(T);
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    if (n > n_ / sizeof(T) + 1) throw CheckpointError(file_ + ": corrupt checkpoint (array length)");
    need(n * sizeof(T));
    v.resize(n);
    std::memcpy(static_cast<void*>(v.data()), p_ + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  bool done() const { return at_ == n_; }
  [[noreturn]] void corrupt(const std::string& what) const {
    throw CheckpointError(file_ + ": corrupt checkpoint (" + what + ")");
  }

 private:
  void need(std::size_t k) {
    if (at_ + k > n_) throw CheckpointError(file_ + ": truncated checkpoint");
  }
  const char* p_;
  std::size_t n_, at_ = 0;
  std::string file_;
};

// The bond pairs column by column (a BondPair's padding is no part of the file).
void bond_pairs(Writer& w, const std::vector<BondPair>& b) {
  const BondColumns c = BondColumns::of(b);
  w.vec(c.i);
  w.vec(c.j);
  w.vec(c.rest);
  w.vec(c.strength);
}
void bond_pairs(Reader& r, std::vector<BondPair>& b) {
  BondColumns c;
  r.vec(c.i);
  r.vec(c.j);
  r.vec(c.rest);
  r.vec(c.strength);
  try {
    b = c.pairs();
  } catch (const std::invalid_argument&) {
    r.corrupt("bond pairs");
  }
}

template <class IO, class S>
void fields(IO& io, S& s) {
  // The particle arrays in the order of sim/core/fields.h, then the bond states.
#define ICEDEM_CHECKPOINT_FIELD(name, T, init, use, rw, doc) io.vec(s.state.name);
  ICEDEM_PARTICLE_FIELDS(ICEDEM_CHECKPOINT_FIELD)
#undef ICEDEM_CHECKPOINT_FIELD
  io.vec(s.state.bond_state);
  bond_pairs(io, s.state.bonds);
  io.vec(s.x_ref);
  io.vec(s.leg_offset);
  io.vec(s.leg_velocity);
  io.vec(s.leg_interval);
  io.vec(s.s_jgi);
  io.vec(s.l_p);
  io.vec(s.l_n);
  io.vec(s.rev_start);
  io.vec(s.rev_slot);
  io.vec(s.spring);
  io.pod(s.steps);
  io.pod(s.rebuilds);
  io.pod(s.check_step);
  io.pod(s.check_pending);
  io.pod(s.kick_pending);
  io.pod(s.status);
  io.pod(s.fastest_key);
  io.pod(s.fastest_read);
  io.pod(s.fastest);
  io.pod(s.drive);
  io.pod(s.current);
  io.pod(s.anchor_shift);
}

}  // namespace

std::uint32_t crc32_of(const std::string& text) {
  return static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(text.data()), static_cast<uInt>(text.size())));
}

void write_checkpoint(const std::string& path, const StepperSnapshot& s, std::uint32_t scene_crc,
                      const std::string& record) {
  Writer w;
  auto& mut = const_cast<StepperSnapshot&>(s);  // fields() is shared with the reader
  fields(w, mut);
  w.pod(static_cast<std::uint64_t>(record.size()));
  w.buf.insert(w.buf.end(), record.begin(), record.end());
  const std::uint32_t crc = static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(w.buf.data()), static_cast<uInt>(w.buf.size())));
  std::string file;
  const std::uint64_t size = w.buf.size();
  file.reserve(28 + w.buf.size());
  file.append(kMagic, 8);
  file.append(reinterpret_cast<const char*>(&kCheckpointVersion), 4);
  file.append(reinterpret_cast<const char*>(&scene_crc), 4);
  file.append(reinterpret_cast<const char*>(&size), 8);
  file.append(w.buf.data(), w.buf.size());
  file.append(reinterpret_cast<const char*>(&crc), 4);
  try {
    write_file_atomic(path, file);
  } catch (const std::filesystem::filesystem_error& e) {
    throw CheckpointError(std::string("writing the checkpoint failed (disk full?): ") + e.what());
  }
}

CheckpointWriter::~CheckpointWriter() {
  if (thread_.joinable()) thread_.join();
  if (error_) {
    try {
      std::rethrow_exception(error_);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "icedem: %s\n", e.what());
    }
  }
}

void CheckpointWriter::write(std::string path, StepperSnapshot s, std::uint32_t scene_crc, std::string record) {
  wait();
  // The writer blocks every signal (it inherits the mask set here), so that a stop (SIGINT,
  // SIGTERM) reaches the run's thread, and no write or fsync of the checkpoint is interrupted.
  sigset_t all, old;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, &old);
  thread_ = std::thread([this, path = std::move(path), s = std::move(s), scene_crc, record = std::move(record)] {
    try {
      write_checkpoint(path, s, scene_crc, record);
    } catch (...) {
      error_ = std::current_exception();  // read by wait() after the join
    }
  });
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
}

void CheckpointWriter::wait() {
  if (thread_.joinable()) thread_.join();
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

std::string encode_record(const RunRecord& r) {
  Writer w;
  w.pod(static_cast<std::uint64_t>(r.loads.size()));
  for (const auto& s : r.loads) {
    w.pod(s.time);
    w.vec(s.legs);
    w.pod(s.rig);
    w.pod(s.steps);
  }
  w.vec(r.jams);
  return std::string(w.buf.begin(), w.buf.end());
}

RunRecord decode_record(const std::string& bytes, const std::string& file) {
  RunRecord r;
  if (bytes.empty()) return r;
  Reader rd(bytes.data(), bytes.size(), file);
  std::uint64_t n = 0;
  rd.pod(n);
  if (n > bytes.size()) throw CheckpointError(file + ": corrupt checkpoint (record length)");
  r.loads.resize(n);
  for (auto& s : r.loads) {
    rd.pod(s.time);
    rd.vec(s.legs);
    rd.pod(s.rig);
    rd.pod(s.steps);
  }
  rd.vec(r.jams);
  if (!rd.done()) throw CheckpointError(file + ": corrupt checkpoint (record)");
  return r;
}

StepperSnapshot read_checkpoint(const std::string& path, std::uint32_t scene_crc, std::string* record) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw CheckpointError(path + ": cannot open checkpoint");
  std::vector<char> all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t head = 8 + 4 + 4 + 8;
  if (all.size() < head + 4 || std::memcmp(all.data(), kMagic, 8) != 0)
    throw CheckpointError(path + ": not an icedem checkpoint");
  std::uint32_t version, scene, crc;
  std::uint64_t size;
  std::memcpy(&version, all.data() + 8, 4);
  std::memcpy(&scene, all.data() + 12, 4);
  std::memcpy(&size, all.data() + 16, 8);
  if (version != kCheckpointVersion)
    throw CheckpointError(path + ": checkpoint format version " + std::to_string(version) + ", this icedem reads " +
                          std::to_string(kCheckpointVersion));
  if (all.size() != head + size + 4) throw CheckpointError(path + ": truncated checkpoint");
  std::memcpy(&crc, all.data() + head + size, 4);
  const std::uint32_t got =
      static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(all.data() + head), static_cast<uInt>(size)));
  if (got != crc) throw CheckpointError(path + ": checksum mismatch, the checkpoint is corrupt");
  if (scene != scene_crc)
    throw CheckpointError(path + ": checkpoint belongs to another scene (resolved.toml changed since it was written)");
  StepperSnapshot s;
  Reader r(all.data() + head, size, path);
  fields(r, s);
  std::uint64_t rn = 0;
  r.pod(rn);
  std::string rec(rn <= size ? rn : 0, '\0');
  if (rn > size) throw CheckpointError(path + ": corrupt checkpoint (record length)");
  for (auto& c : rec) r.pod(c);
  if (!r.done()) throw CheckpointError(path + ": trailing bytes in checkpoint");
  if (record) *record = std::move(rec);
  return s;
}

}  // namespace icedem::io
