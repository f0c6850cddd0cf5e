// The envelope shared by all model files (internal to learning/):
//   {"format": "ecotraj-model", "version": 1, "checksum": H, "model": {...}}
// with H the FNV-1a hash of the compact dump of "model". Reading validates the envelope, the
// checksum and the model's "kind", so a truncated or edited file is refused with a message
// naming the file; the kind-specific loader then validates the payload's fields.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "ecotraj/learning/model_file_error.h"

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

Json FromVector(const Eigen::VectorXd& x);
Json FromMatrix(const Eigen::MatrixXd& m);  ///< rows
/// A finite vector of exactly `size` entries (throws ModelFileError naming `what`).
Eigen::VectorXd ToVector(const Json& j, int size, const std::string& what);
Eigen::MatrixXd ToMatrix(const Json& j, int rows, int cols, const std::string& what);

}  // namespace model_file
}  // namespace ecotraj::learning
