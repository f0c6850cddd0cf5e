// ECOTRAJ_TEST_UNDER_ASAN: 1 in a build with AddressSanitizer (gcc's __SANITIZE_ADDRESS__ or
// clang's __has_feature(address_sanitizer)), else 0. For the few tests whose check cannot run
// there (address-space limits, malloc interposition); they skip, and run in the normal build.
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define ECOTRAJ_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ECOTRAJ_TEST_UNDER_ASAN 1
#endif
#endif
#ifndef ECOTRAJ_TEST_UNDER_ASAN
#define ECOTRAJ_TEST_UNDER_ASAN 0
#endif
