// The exceptions a call throws, checked by type and by what the message mentions.
#pragma once

#include <gtest/gtest.h>

#include <exception>
#include <string>
#include <vector>

namespace ecotraj::test {

/// Runs `call`, which must throw an E whose message contains every one of `fragments`; `what`
/// names the expected error in the failure messages ("DatasetError", "LearningDataError for
/// DIR"). Another exception, or none, is a test failure.
template <typename E, typename F>
void ExpectErrorMentioning(F&& call, const std::vector<std::string>& fragments,
                           const std::string& what) {
  try {
    call();
    ADD_FAILURE() << "no " << what;
  } catch (const E& e) {
    const std::string message = e.what();
    for (const std::string& fragment : fragments) {
      EXPECT_NE(message.find(fragment), std::string::npos)
          << "message '" << message << "' does not mention '" << fragment << "'";
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not a " << what << ": " << e.what();
  }
}

}  // namespace ecotraj::test
