#include "ecotraj/dynamics/base/json_keys.h"

#include <nlohmann/json.hpp>
#include <set>
#include <vector>

namespace ecotraj {

std::string FindDuplicateJsonKey(const std::string& json_text) {
  using Json = nlohmann::json;
  struct Level {
    std::set<std::string> keys;
    std::string path;  // of this object
    std::string last;  // its key being parsed
  };
  std::vector<Level> stack;
  std::string pending_key;  // key of the value about to start
  std::string found;
  auto callback = [&](int /*depth*/, Json::parse_event_t event, Json& parsed) {
    if (!found.empty()) return true;
    switch (event) {
      case Json::parse_event_t::object_start: {
        std::string path = stack.empty() ? "" : stack.back().path + "/" + stack.back().last;
        stack.push_back({{}, std::move(path), ""});
        break;
      }
      case Json::parse_event_t::object_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case Json::parse_event_t::key:
        if (!stack.empty() && parsed.is_string()) {
          const std::string key = parsed.get<std::string>();
          if (!stack.back().keys.insert(key).second) {
            found = "key '" + key + "' appears twice in " +
                    (stack.back().path.empty() ? std::string("the top-level object")
                                               : stack.back().path);
          }
          stack.back().last = key;
        }
        break;
      case Json::parse_event_t::array_start:
        // Objects inside arrays get the array's path with [].
        if (!stack.empty()) stack.back().last += "[]";
        break;
      default:
        break;
    }
    return true;
  };
  try {
    // Kept in a variable: gcc's warn_unused_result is not silenced by a cast to void.
    const Json parsed = Json::parse(json_text, callback, /*allow_exceptions=*/true);
    static_cast<void>(parsed);
  } catch (const Json::exception&) {
    return "";
  }
  return found;
}

}  // namespace ecotraj
