// The JSON the command line prints (`--json`), read back for assertions.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ecotraj::test {

/// `text` parsed as one JSON document; a test failure quoting the text and an empty object when
/// it is not JSON.
inline nlohmann::json ParseJson(const std::string& text) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    ADD_FAILURE() << "not JSON:\n" << text;
    return nlohmann::json::object();
  }
  return j;
}

/// Success when `j` is an object with every key in `keys`; the failure names the missing ones.
inline ::testing::AssertionResult HasKeys(const nlohmann::json& j,
                                          std::initializer_list<const char*> keys) {
  if (!j.is_object()) return ::testing::AssertionFailure() << "not a JSON object: " << j.dump();
  std::string missing;
  for (const char* key : keys) {
    if (!j.contains(key)) missing += std::string(missing.empty() ? "" : ", ") + key;
  }
  if (!missing.empty()) return ::testing::AssertionFailure() << "missing keys: " << missing;
  return ::testing::AssertionSuccess();
}

/// A JSON array of numbers as a vector (throws nlohmann::json::exception for anything else).
inline Eigen::VectorXd ToVector(const nlohmann::json& array) {
  const std::vector<double> x = array.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

}  // namespace ecotraj::test
