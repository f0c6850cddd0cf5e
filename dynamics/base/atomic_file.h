// File output that never leaves a half-written file and never replaces what is not a file.
//
// WriteFileAtomically(path, content):
//   - a missing path or a regular file: the content goes to a new temporary file beside it, is
//     flushed to disk and renamed over the target only when complete, so a reader sees the old
//     or the new file, never a part; a failed write leaves the previous file as it was. A
//     replaced file keeps its permission bits.
//   - a symbolic link: followed (to its final target, up to 32 links), and that target is
//     written as above; the link itself stays a link.
//   - anything else that exists (a character or block device such as /dev/null, a FIFO, a
//     socket): written straight to, never replaced or removed.
//   - a directory: refused.
// Missing parent directories are created.
#pragma once

#include <string>

namespace ecotraj {

/// Writes `content` to `path` as described above. Throws FileError (error.h) naming the path and
/// the reason on failure.
void WriteFileAtomically(const std::string& path, const std::string& content);

/// Checks, before long work, that WriteFileAtomically(path, ...) can succeed: the path is not a
/// directory, its (created if missing) directory accepts a new file, and an existing target
/// that is not a regular file can be opened for writing. Leaves nothing behind except the
/// created directories. Throws FileError naming the path and the reason.
void CheckWritable(const std::string& path);

}  // namespace ecotraj
