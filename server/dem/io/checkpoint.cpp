#include "server/dem/io/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace snowpile::dem {

namespace {

// The last byte is the format version: 2 added the JKR warm start to the contact
// history, 3 the neighbor list's fixed spheres, 4 each sphere's reach in their
// place, 5 the contact-steps in the run's statistics, 6 the JKR root's inverse
// slope in the contact history, 7 that slope gone again (derived from the root
// each step), 8 each body's held drag factor (SimulationConfig::drag_refresh_steps).
// A file of another version is not an error: the run starts over.
constexpr char kMagic[8] = {'S', 'N', 'O', 'W', 'C', 'K', 'P', '8'};

void write_all(int fd, const std::string& bytes, const std::string& path) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw CheckpointError("cannot write checkpoint '" + path + "'");
    done += static_cast<size_t>(n);
  }
}

}  // namespace

void write_checkpoint(const std::string& path, const std::string& key, const std::string& state) {
  StateWriter payload;
  payload.put(key);
  payload.put(state);
  std::string file(kMagic, sizeof kMagic);
  // The checksum: a torn or bit-flipped file is refused, not resumed.
  const uint64_t sum = fnv1a_64(payload.bytes());
  file.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  file += payload.bytes();

  const std::filesystem::path target(path);
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (fd < 0) throw CheckpointError("cannot create checkpoint '" + tmp + "'");
  try {
    write_all(fd, file, tmp);
    if (::fsync(fd) != 0) throw CheckpointError("cannot fsync checkpoint '" + tmp + "'");
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw CheckpointError("cannot rename checkpoint to '" + path + "'");
  // The rename itself is durable only once the folder is synced.
  const std::string dir = target.has_parent_path() ? target.parent_path().string() : ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

bool read_checkpoint(const std::string& path, const std::string& key, std::string& state) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  const std::string file((std::istreambuf_iterator<char>(in)), {});
  if (file.size() >= sizeof kMagic && file.compare(0, sizeof kMagic - 1, kMagic, sizeof kMagic - 1) == 0 &&
      file[sizeof kMagic - 1] != kMagic[sizeof kMagic - 1]) {
    return false;
  }
  if (file.size() < sizeof kMagic + sizeof(uint64_t) || file.compare(0, sizeof kMagic, kMagic, sizeof kMagic) != 0) {
    throw CheckpointError("'" + path + "' is not a snowpile checkpoint");
  }
  uint64_t sum = 0;
  std::memcpy(&sum, file.data() + sizeof kMagic, sizeof sum);
  std::string payload = file.substr(sizeof kMagic + sizeof sum);
  if (fnv1a_64(payload) != sum) throw CheckpointError("checkpoint '" + path + "' fails its checksum");
  StateReader reader(std::move(payload));
  std::string stored_key;
  reader.get(stored_key);
  if (stored_key != key) return false;
  reader.get(state);
  return true;
}

}  // namespace snowpile::dem
