// An environment variable set (or unset) for one scope, for tests of behaviour that reads it.
#pragma once

#include <cstdlib>
#include <string>

namespace ecotraj::test {

/// Sets `name` to `value` (nullptr: unsets it) and restores the previous state when it goes.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : ScopedEnv(name) { Set(value); }
  /// Only saves the state of `name`; the test may change it, it is restored all the same.
  explicit ScopedEnv(const char* name) : name_(name) {
    if (const char* old = std::getenv(name)) had_ = true, old_ = old;
  }
  ~ScopedEnv() { Set(had_ ? old_.c_str() : nullptr); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  void Set(const char* value) const {
    if (value) {
      ::setenv(name_.c_str(), value, 1);
    } else {
      ::unsetenv(name_.c_str());
    }
  }
  std::string name_;
  bool had_ = false;
  std::string old_;
};

}  // namespace ecotraj::test
