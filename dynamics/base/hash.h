// Content hashes that identify files and data (datasets, configs, model payloads). Not
// cryptographic: they detect edits, truncation and mismatched inputs, not tampering.
#pragma once

#include <string>

namespace ecotraj {

/// 64-bit FNV-1a-style hash of `bytes`, as 16 lower-case hex digits: h = 1469598103934665603,
/// then for each byte h = (h xor byte) * 1099511628211 mod 2^64. (The offset basis differs from
/// the published FNV one; it is kept because every dataset and model file written so far
/// carries hashes made with it.)
std::string HashBytes(const std::string& bytes);

}  // namespace ecotraj
