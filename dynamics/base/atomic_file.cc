#include "ecotraj/dynamics/base/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& path, const std::string& why) {
  throw FileError("cannot write '" + path + "': " + why);
}

// Writes all of `content` to fd; false on an error (errno set).
bool WriteAll(int fd, const std::string& content) {
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  return true;
}

// The final target of `path` after following symbolic links.
fs::path FollowLinks(const std::string& original) {
  fs::path p(original);
  for (int hops = 0; hops < 32; ++hops) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(p, ec))) return p;
    const fs::path next = fs::read_symlink(p, ec);
    if (ec) Fail(original, "cannot read the symbolic link '" + p.string() + "': " + ec.message());
    p = next.is_absolute() ? next : p.parent_path() / next;
  }
  Fail(original, "more than 32 symbolic links");
}

void WriteStraight(const std::string& original, const fs::path& target,
                   const std::string& content) {
  const int fd = ::open(target.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) Fail(original, std::strerror(errno));
  const bool ok = WriteAll(fd, content);
  const int saved = errno;
  ::close(fd);
  if (!ok) Fail(original, std::strerror(saved));
}

// What a write to a path goes to: the final target of its links, and whether it exists.
struct Target {
  fs::path path;
  struct stat st {};
  bool exists = false;
  // A device, FIFO or socket: written straight to, never replaced.
  bool special() const { return exists && !S_ISREG(st.st_mode); }
};

// The target of `path`; refuses an empty path and a directory.
Target Resolve(const std::string& path) {
  if (path.empty()) Fail(path, "the path is empty");
  Target target;
  target.path = FollowLinks(path);
  target.exists = ::stat(target.path.c_str(), &target.st) == 0;
  if (target.exists && S_ISDIR(target.st.st_mode)) Fail(path, "it is a directory");
  return target;
}

// The directory of `target`, created with its parents when missing.
fs::path CreateParentDirectory(const std::string& path, const fs::path& target) {
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) {
    Fail(path, "cannot create directory '" + dir.string() + "'" + (ec ? ": " + ec.message() : ""));
  }
  return dir;
}

}  // namespace

void CheckWritable(const std::string& path) {
  const Target target = Resolve(path);
  if (target.special()) {
    if (::access(target.path.c_str(), W_OK) != 0) Fail(path, std::strerror(errno));
    return;
  }
  const fs::path dir = CreateParentDirectory(path, target.path);
  const std::string probe =
      (dir / ("." + target.path.filename().string() + ".probe." + std::to_string(::getpid())))
          .string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) Fail(path, std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  const Target target = Resolve(path);
  if (target.special()) {
    WriteStraight(path, target.path, content);
    return;
  }
  const fs::path dir = CreateParentDirectory(path, target.path);
  static std::atomic<unsigned> counter{0};
  const std::string tmp = (dir / ("." + target.path.filename().string() + ".tmp." +
                                  std::to_string(::getpid()) + "." + std::to_string(counter++)))
                              .string();
  // A new file gets 0666 less the umask, as open() gives; a replaced one keeps its permissions.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) Fail(path, std::strerror(errno));
  bool ok = WriteAll(fd, content) &&
            (!target.exists || ::fchmod(fd, target.st.st_mode & 07777) == 0) && ::fsync(fd) == 0;
  int saved = errno;
  if (::close(fd) != 0 && ok) ok = false, saved = errno;
  if (ok && std::rename(tmp.c_str(), target.path.c_str()) != 0) ok = false, saved = errno;
  if (!ok) {
    ::unlink(tmp.c_str());
    Fail(path, std::strerror(saved));
  }
}

}  // namespace ecotraj
