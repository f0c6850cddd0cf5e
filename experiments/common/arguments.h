// Command-line values of the experiment programs (dataset_table, oracle_resolution) and the
// `ecotraj` command line: `--name value` options and comma-separated lists.
#pragma once

#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace ecotraj::experiments {

/// The items of "a,b,c" (split at each ','; "" has none and a trailing ',' adds none).
inline std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) items.push_back(item);
  return items;
}

/// Reads argv[1..argc) as `--name value` pairs, calling options.at(name)(value) for each in
/// order. False for a name that is not in `options` or that has no value after it (the caller
/// then prints its usage).
inline bool ParseOptions(
    int argc, char** argv,
    const std::map<std::string, std::function<void(const std::string&)>>& options) {
  for (int i = 1; i < argc; ++i) {
    const auto it = options.find(argv[i]);
    if (it == options.end() || i + 1 >= argc) return false;
    it->second(argv[++i]);
  }
  return true;
}

}  // namespace ecotraj::experiments
