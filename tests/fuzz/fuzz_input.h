// Helpers shared by the fuzz targets (header-only, included by each <target>_fuzzer.cc).
//
// A target feeds the bytes to a real parser inside RefusalsAreExpected: an ecotraj::Error (the
// library's documented refusal) ends the input quietly; any other exception escapes, and
// libFuzzer reports it (as it reports a crash, a sanitizer finding, a leak or a timeout).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::fuzz {

template <typename Parse>
void RefusalsAreExpected(Parse&& parse) {
  try {
    parse();
  } catch (const Error&) {
  }
}

/// The bytes as a string.
inline std::string Bytes(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// A file of this process, rewritten for each input, for parsers that read only from a path:
/// $TMPDIR (or /tmp)/ecotraj-fuzz-<pid>-<name>.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& name) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/ecotraj-fuzz-" +
            std::to_string(static_cast<long>(getpid())) + "-" + name;
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  /// Writes `bytes` as the file's whole content and returns its path.
  const std::string& Write(const std::string& bytes) const {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() || std::fclose(f)) {
      std::perror(path_.c_str());
      std::abort();
    }
    return path_;
  }

 private:
  std::string path_;
};

}  // namespace ecotraj::fuzz
