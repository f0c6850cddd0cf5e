// Atomic file output: the content goes to a temporary file beside the target, is flushed, and is
// renamed over the target only when complete, so a reader never sees a half-written file and a
// failed write leaves any previous file intact.
#pragma once

#include <string>

namespace ecotraj {

/// Writes `content` to `path` atomically, creating missing parent directories. Throws
/// FileError (error.h) naming the path on failure.
void WriteFileAtomically(const std::string& path, const std::string& content);

}  // namespace ecotraj
