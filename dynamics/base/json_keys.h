// Reading JSON input strictly: the text parsed with its source named in the error, unknown keys
// refused, duplicate keys found. The JSON grammar allows duplicate keys and parsers keep one value
// silently (nlohmann keeps the last); FindDuplicateJsonKey finds them (the actuator-file reader
// refuses them).
//
// ParseJson and CheckKeys are templates on the nlohmann type a reader uses (nlohmann::json,
// nlohmann::ordered_json) and on the module error they throw (RobotDescriptionError,
// DatasetError, ...); this header itself does not include nlohmann.
#pragma once

#include <set>
#include <string>

namespace ecotraj {

/// The first key that appears twice in one object of `json_text`, as a message naming it and
/// its object's path ("key 'r' appears twice in /joints/shoulder"), or "" when there is none.
/// Text that is not valid JSON gives "" (the caller's parser reports that).
std::string FindDuplicateJsonKey(const std::string& json_text);

/// `json_text` parsed as a Json document; text that is not JSON throws
/// Error("WHERE is not valid JSON: <the parser's message>"), `where` naming the source
/// ("actuator file 'ur5e.actuators.json'").
template <typename Error, typename Json>
Json ParseJson(const std::string& json_text, const std::string& where) {
  try {
    return Json::parse(json_text);
  } catch (const typename Json::exception& e) {  // parse_error, or out_of_range: 1e999
    throw Error(where + " is not valid JSON: " + e.what());
  }
}

/// Throws Error("WHERE: unknown key 'K'") for the first key K of the object `j` (in its
/// iteration order) that is not in `allowed`.
template <typename Error, typename Json>
void CheckKeys(const Json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!allowed.count(it.key())) throw Error(where + ": unknown key '" + it.key() + "'");
  }
}

}  // namespace ecotraj
