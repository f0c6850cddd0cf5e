#include "ecotraj/learning/model_file.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/dynamics/base/json_keys.h"

namespace ecotraj::learning::model_file {

void Write(const std::string& path, const Json& model, int indent) {
  Json file;
  file["format"] = "ecotraj-model";
  file["version"] = 1;
  file["checksum"] = HashBytes(model.dump());
  file["model"] = model;
  WriteFileAtomically(path, file.dump(indent) + "\n");
}

Json Read(const std::string& path, const std::string& kind) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError("cannot open model file '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string where = Where(path);
  Json file;
  try {
    file = Json::parse(buffer.str());
  } catch (const Json::exception& e) {  // parse_error, or out_of_range: a number like 1e999
    throw ModelFileError(where + " is not valid JSON (truncated?): " + e.what());
  }
  // The parser keeps one of two values of a key silently.
  if (const std::string dup = FindDuplicateJsonKey(buffer.str()); !dup.empty()) {
    throw ModelFileError(where + ": " + dup);
  }
  return NamingFile(where, [&] {
    if (file.value("format", "") != "ecotraj-model") {
      throw ModelFileError("\"format\" is not ecotraj-model");
    }
    if (file.value("version", 0) != 1) {
      throw ModelFileError("unsupported version (this build reads 1)");
    }
    const Json& m = file.at("model");
    if (file.at("checksum").get<std::string>() != HashBytes(m.dump())) {
      throw ModelFileError("checksum mismatch: the file was modified after it was written");
    }
    if (!kind.empty() && m.at("kind") != kind) throw ModelFileError("kind is not " + kind);
    m.at("kind").get<std::string>();
    return m;
  });
}

std::string Where(const std::string& path) { return "model file '" + path + "'"; }

Json FromVector(const Eigen::VectorXd& x) {
  return std::vector<double>(x.data(), x.data() + x.size());
}

Json FromMatrix(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (int r = 0; r < m.rows(); ++r) rows.push_back(FromVector(m.row(r).transpose()));
  return rows;
}

Eigen::VectorXd ToVector(const Json& j, int size, const std::string& what) {
  if (!j.is_array() || static_cast<int>(j.size()) != size) {
    throw ModelFileError(what + " must have " + std::to_string(size) + " numbers");
  }
  Eigen::VectorXd x(size);
  for (int k = 0; k < size; ++k) {
    if (!j[k].is_number() || !std::isfinite(j[k].get<double>())) {
      throw ModelFileError(what + " entry " + std::to_string(k) + " is not a finite number");
    }
    x(k) = j[k].get<double>();
  }
  return x;
}

Eigen::MatrixXd ToMatrix(const Json& j, int rows, int cols, const std::string& what) {
  if (!j.is_array() || static_cast<int>(j.size()) != rows) {
    throw ModelFileError(what + " must have " + std::to_string(rows) + " rows");
  }
  // Every row's length first, so the matrix allocated is no larger than the file's numbers.
  for (int r = 0; r < rows; ++r) {
    if (!j[r].is_array() || static_cast<int>(j[r].size()) != cols) {
      throw ModelFileError(what + " row " + std::to_string(r) + " must have " +
                           std::to_string(cols) + " numbers");
    }
  }
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) m.row(r) = ToVector(j[r], cols, what).transpose();
  return m;
}

std::string Kind(const std::string& path) { return Read(path, "").at("kind").get<std::string>(); }

TargetKind ToTargetKind(const Json& j) {
  const std::string target = j;
  if (target != "residual" && target != "naive") throw ModelFileError("unknown target");
  return target == "residual" ? TargetKind::kResidual : TargetKind::kNaive;
}

long long ToInteger(const Json& j, long long lo, long long hi, const std::string& what) {
  const bool in_range =
      j.is_number_unsigned()
          ? j.get<unsigned long long>() <= static_cast<unsigned long long>(hi) &&
                static_cast<long long>(j.get<unsigned long long>()) >= lo
          : j.is_number_integer() && j.get<long long>() >= lo && j.get<long long>() <= hi;
  if (!in_range) {
    throw ModelFileError(what + " = " + j.dump() + " must be an integer in [" + std::to_string(lo) +
                         ", " + std::to_string(hi) + "]");
  }
  return j.get<long long>();
}

Json FromRobotFiles(const RobotFileHashes& files) {
  return {{"urdf_hash", files.urdf_hash}, {"actuators_hash", files.actuators_hash}};
}

RobotFileHashes ToRobotFiles(const Json& model) {
  RobotFileHashes files;
  if (!model.contains("robot_files")) return files;
  const Json& f = model.at("robot_files");
  files.urdf_hash = f.at("urdf_hash").get<std::string>();
  files.actuators_hash = f.at("actuators_hash").get<std::string>();
  return files;
}

int ToNv(const Json& j) { return static_cast<int>(ToInteger(j, 1, kMaxModelJoints, "nv")); }

Json FromNormalizer(const Normalizer& n) {
  return {{"shift", FromVector(n.shift)}, {"scale", FromVector(n.scale)}};
}

Normalizer ToNormalizer(const Json& j, int size, const std::string& what) {
  Normalizer n;
  n.shift = ToVector(j.at("shift"), size, what + " shift");
  n.scale = ToVector(j.at("scale"), size, what + " scale");
  return n;
}

}  // namespace ecotraj::learning::model_file
