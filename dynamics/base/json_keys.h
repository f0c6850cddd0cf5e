// Duplicate keys in JSON text. The JSON grammar allows them and parsers keep one value silently
// (nlohmann keeps the last), so every file ecotraj reads (actuator files, dataset configs, model
// files) is checked with this before its values are used.
#pragma once

#include <string>

namespace ecotraj {

/// The first key that appears twice in one object of `json_text`, as a message naming it and
/// its object's path ("key 'r' appears twice in /joints/shoulder"), or "" when there is none.
/// Text that is not valid JSON gives "" (the caller's parser reports that).
std::string FindDuplicateJsonKey(const std::string& json_text);

}  // namespace ecotraj
