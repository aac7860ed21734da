#pragma once
/// Checkpoints of a running scene: the whole DEM state as bytes, written
/// atomically (temp file, fsync, rename, fsync of the folder) so that a crash
/// leaves either the old checkpoint or the new one, never half of one.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "server/dem/contact/histories.h"
#include "server/dem/contact/pair_model.h"
#include "server/dem/types.h"

namespace snowpile::dem {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Contact k's history fields, in one list for saving and loading: the moment
/// sits where it did when it was part of ContactState, so the file is the same.
template <class Histories, class Archive>
void contact_history_fields(Histories& h, size_t k, Archive& archive) {
  auto& c = h.states[k];
  archive(c.tangential_spring_m, h.rolling_moments_n_m[k], c.damping_beta, c.jkr_a0_m, c.jkr_overlap_per_unit,
          c.jkr_root, c.active);
}

/// Appends plain values and arrays of them to a byte string. `w(a, b, c)` puts
/// each in turn, so one field list, called with a writer or a reader, both saves
/// and loads.
class StateWriter {
 public:
  template <class... T>
  void operator()(const T&... values) {
    (put(values), ...);
  }
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void put(const Vec3& v) {
    for (int k = 0; k < 3; ++k) put(v[k]);
  }
  void put(const Quat& q) {
    for (int k = 0; k < 4; ++k) put(q.coeffs()[k]);
  }
  void put(const contact::ContactHistories& h) {
    put(static_cast<uint64_t>(h.size()));
    for (size_t k = 0; k < h.size(); ++k) contact_history_fields(h, k, *this);
  }
  void put(const std::string& s) {
    put(static_cast<uint64_t>(s.size()));
    bytes_.append(s);
  }
  template <class A, class B>
  void put(const std::pair<A, B>& p) {
    put(p.first);
    put(p.second);
  }
  template <class T>
  void put(const std::vector<T>& values) {
    put(static_cast<uint64_t>(values.size()));
    for (const auto& v : values) put(v);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

/// Reads back what StateWriter wrote, in the same order; throws CheckpointError
/// on a short or inconsistent buffer.
class StateReader {
 public:
  explicit StateReader(std::string bytes) : bytes_(std::move(bytes)) {}

  template <class... T>
  void operator()(T&... values) {
    (get(values), ...);
  }
  template <class T>
  void get(T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
  }
  void get(Vec3& v) {
    for (int k = 0; k < 3; ++k) get(v[k]);
  }
  void get(Quat& q) {
    for (int k = 0; k < 4; ++k) get(q.coeffs()[k]);
  }
  void get(contact::ContactHistories& h) {
    uint64_t n = 0;
    get(n);
    if (n > bytes_.size() - at_) throw CheckpointError("checkpoint is corrupt: an array longer than the file");
    h.clear();
    h.resize(n);
    for (size_t k = 0; k < n; ++k) contact_history_fields(h, k, *this);
  }
  void get(std::string& s) {
    uint64_t n = 0;
    get(n);
    need(n);
    s.assign(bytes_.data() + at_, n);
    at_ += n;
  }
  template <class A, class B>
  void get(std::pair<A, B>& p) {
    get(p.first);
    get(p.second);
  }
  template <class T>
  void get(std::vector<T>& values) {
    uint64_t n = 0;
    get(n);
    if (n > bytes_.size() - at_) throw CheckpointError("checkpoint is corrupt: an array longer than the file");
    values.resize(n);
    for (auto& v : values) get(v);
  }
  bool at_end() const { return at_ == bytes_.size(); }
  size_t remaining() const { return bytes_.size() - at_; }

 private:
  void need(size_t n) const {
    if (n > bytes_.size() - at_) throw CheckpointError("checkpoint is truncated");
  }
  std::string bytes_;
  size_t at_ = 0;
};

/// FNV-1a, 64 bit, continuing from `h`: the checkpoint checksum and the job
/// store's spec identity key (neither a security boundary).
inline uint64_t fnv1a_64(std::string_view bytes, uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// Writes `key` (what the state belongs to: the canonical spec) and `state` to
/// `path` atomically, with a checksum.
void write_checkpoint(const std::string& path, const std::string& key, const std::string& state);

/// The state stored at `path` for `key`; false when there is no checkpoint, or
/// it belongs to another key. Throws CheckpointError when it is corrupt.
bool read_checkpoint(const std::string& path, const std::string& key, std::string& state);

}  // namespace snowpile::dem
