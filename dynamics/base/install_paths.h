// Where ecotraj's data files live: the shipped robot models and the dataset configs.
//
// Installed (`cmake --install build --prefix P`), the libraries are in P/lib and the data in
// P/share/ecotraj/{models,datasets}; the build tree has the same layout (build/lib,
// build/share/ecotraj -> the source folders). The share directory is found relative to the
// library holding this code, so an installed copy can be moved as a whole.
#pragma once

#include <string>

namespace ecotraj {

/// The share/ecotraj directory: found from the directory of this library (LIBDIR/../share/ecotraj
/// for the usual layout) when it exists, else the build tree's. Never empty.
std::string ShareDirectory();

/// $`variable` when set and non-empty, else ShareDirectory() + "/" + `sub`.
std::string DataDirectory(const char* variable, const std::string& sub);

}  // namespace ecotraj
