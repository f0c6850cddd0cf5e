// Reading a whole file for the dataset module (internal).
#pragma once

#include <string>

namespace ecotraj::ocp {

/// The bytes of `path`; throws DatasetError "cannot open <what> '<path>'".
std::string ReadText(const std::string& path, const std::string& what);

}  // namespace ecotraj::ocp
