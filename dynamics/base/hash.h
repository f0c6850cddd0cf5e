// Content hashes that identify files and data (datasets, configs, model payloads). Not
// cryptographic: they detect edits, truncation and mismatched inputs, not tampering.
#pragma once

#include <string>

namespace ecotraj {

/// 64-bit FNV-1a hash of `bytes`, as 16 lower-case hex digits.
std::string HashBytes(const std::string& bytes);

}  // namespace ecotraj
