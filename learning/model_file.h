// The envelope shared by all model files (internal to learning/):
//   {"format": "ecotraj-model", "version": 1, "checksum": H, "model": {...}}
// with H the FNV-1a hash of the compact dump of "model". Reading validates the envelope, the
// checksum and the model's "kind", so a truncated or edited file is refused with a message
// naming the file, as is a key that appears twice in one object; the kind-specific loader then
// validates the payload's fields, with the readers below for the fields every kind has (target,
// nv, normalisers) inside NamingFile. Every size a file declares is bounded (model_file_error.h)
// and checked before anything is allocated from it.
#pragma once

#include <Eigen/Core>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>

#include "ecotraj/learning/model_file_error.h"
#include "ecotraj/learning/residual_dataset.h"
#include "ecotraj/learning/residual_network.h"

namespace ecotraj::learning {

namespace model_file {

using Json = nlohmann::ordered_json;

/// Writes the envelope around `model` atomically.
void Write(const std::string& path, const Json& model, int indent);

/// Reads and validates the envelope; returns the payload, whose "kind" must be `kind` (any
/// kind when `kind` is empty).
Json Read(const std::string& path, const std::string& kind);
/// The validated file's model kind ("nn-ensemble", "svgp").
std::string Kind(const std::string& path);

/// How errors name the file at `path`: "model file 'PATH'".
std::string Where(const std::string& path);

/// Returns parse() (which reads a file's fields), naming `where` in what it throws: a
/// ModelFileError's message is prefixed with "WHERE: ", any other exception (a missing field, a
/// wrong type) becomes "WHERE is missing a field or has a wrong type: ...".
template <typename Parse>
auto NamingFile(const std::string& where, Parse&& parse) -> decltype(parse()) {
  try {
    return parse();
  } catch (const ModelFileError& e) {
    throw ModelFileError(where + ": " + e.what());
  } catch (const std::exception& e) {
    throw ModelFileError(where + " is missing a field or has a wrong type: " + e.what());
  }
}

Json FromVector(const Eigen::VectorXd& x);
Json FromMatrix(const Eigen::MatrixXd& m);  ///< rows
/// A finite vector of exactly `size` entries (throws ModelFileError naming `what`).
Eigen::VectorXd ToVector(const Json& j, int size, const std::string& what);
Eigen::MatrixXd ToMatrix(const Json& j, int rows, int cols, const std::string& what);

/// An integer in [lo, hi], checked before any conversion; otherwise ModelFileError("WHAT = V must
/// be an integer in [lo, hi]") (a fraction, 1e300 or a string is not one).
long long ToInteger(const Json& j, long long lo, long long hi, const std::string& what);

/// The optional "robot_files": {"urdf_hash", "actuators_hash"} of a payload (empty when absent).
Json FromRobotFiles(const RobotFileHashes& files);
RobotFileHashes ToRobotFiles(const Json& model);

/// "residual" or "naive" (TargetKindName).
TargetKind ToTargetKind(const Json& j);
/// The number of joints, in [1, kMaxModelJoints].
int ToNv(const Json& j);
/// {"shift": [...], "scale": [...]}, each of `size` finite numbers; `what` names it in messages
/// ("input" gives "input shift", "input scale").
Json FromNormalizer(const Normalizer& n);
Normalizer ToNormalizer(const Json& j, int size, const std::string& what);

}  // namespace model_file
}  // namespace ecotraj::learning
