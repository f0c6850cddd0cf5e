// PNG files checked without an image library: signature, IHDR size and a closing IEND chunk.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "tests/common/files.h"

namespace ecotraj::test {

struct PngInfo {
  int width = 0, height = 0;
  std::uintmax_t bytes = 0;
};

/// Success when `path` is a whole PNG: the 8-byte signature, an IHDR chunk first (its width and
/// height into `info`) and the IEND chunk last (a cut file fails).
inline ::testing::AssertionResult IsPng(const std::filesystem::path& path,
                                        PngInfo* info = nullptr) {
  if (!std::filesystem::is_regular_file(path)) {
    return ::testing::AssertionFailure() << path.string() << " is not a file";
  }
  const std::string png = ReadBytes(path);
  static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
  static const std::string kIend("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  if (png.size() < 8 + 25 + 12 || png.compare(0, 8, kSignature) != 0 ||
      png.compare(12, 4, "IHDR") != 0) {
    return ::testing::AssertionFailure() << path.string() << " has no PNG signature and IHDR";
  }
  if (png.compare(png.size() - 12, 12, kIend) != 0) {
    return ::testing::AssertionFailure() << path.string() << " does not end with IEND";
  }
  auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(png[at + i]);
    return static_cast<int>(v);
  };
  if (info) *info = {be32(16), be32(20), png.size()};
  return ::testing::AssertionSuccess();
}

}  // namespace ecotraj::test
