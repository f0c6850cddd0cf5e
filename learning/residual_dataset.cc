#include "ecotraj/learning/residual_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include "ecotraj/dynamics/base/hash.h"

namespace ecotraj::learning {
namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LearningDataError("cannot open '" + path + "'");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

}  // namespace

ResidualDataset ResidualDataset::Subset(const std::vector<int>& rows) const {
  ResidualDataset out;
  out.nv = nv;
  out.system = system;
  out.robot = robot;
  out.hash = hash;
  out.inputs.resize(rows.size(), inputs.cols());
  out.residual.resize(rows.size(), residual.cols());
  out.q.resize(rows.size(), q.cols());
  out.trajectory.resize(rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    out.inputs.row(k) = inputs.row(rows[k]);
    out.residual.row(k) = residual.row(rows[k]);
    out.q.row(k) = q.row(rows[k]);
    out.trajectory[k] = trajectory[rows[k]];
  }
  return out;
}

ResidualDataset LoadResidualDataset(const std::string& dir) {
  ResidualDataset data;
  const std::string meta_path = dir + "/meta.json";
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(ReadText(meta_path));
    data.system = meta.at("system").get<std::string>();
    data.robot = meta.at("robot").at("name").get<std::string>();
    data.nv = static_cast<int>(meta.at("robot").at("joints").size());
  } catch (const LearningDataError&) {
    throw;
  } catch (const std::exception& e) {
    throw LearningDataError("'" + meta_path + "' is not a dataset meta file: " + e.what());
  }
  const int n = data.nv;
  const std::string csv_path = dir + "/samples.csv";
  const std::string text = ReadText(csv_path);
  data.hash = HashBytes(text);
  std::istringstream in(text);
  std::string header;
  std::getline(in, header);
  std::ostringstream expected;
  expected << "traj,xi,t,tf";
  for (const char* name : {"q0", "qf", "q", "prior", "residual"}) {
    for (int i = 1; i <= n; ++i) expected << "," << name << "_" << i;
  }
  if (header != expected.str()) {
    throw LearningDataError("'" + csv_path + "' has an unexpected header (expected " +
                            std::to_string(n) + " joints: " + expected.str() + ")");
  }
  const int columns = 4 + 5 * n;
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    std::vector<double> row(columns);
    const char* p = line.c_str();
    for (int c = 0; c < columns; ++c) {
      char* end = nullptr;
      row[c] = std::strtod(p, &end);
      const bool last = c == columns - 1;
      if (end == p || !std::isfinite(row[c]) || (last ? *end != '\0' : *end != ',')) {
        throw LearningDataError("'" + csv_path + "' line " + std::to_string(line_number) +
                                ": column " + std::to_string(c + 1) +
                                " is not a finite number or the row has the wrong length");
      }
      p = end + (last ? 0 : 1);
    }
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw LearningDataError("'" + csv_path + "' has no samples");
  const int count = static_cast<int>(rows.size());
  data.inputs.resize(count, 2 * n + 2);
  data.residual.resize(count, n);
  data.q.resize(count, n);
  data.trajectory.resize(count);
  for (int k = 0; k < count; ++k) {
    const std::vector<double>& r = rows[k];
    data.trajectory[k] = static_cast<int>(r[0]);
    data.inputs(k, 0) = r[1];
    for (int i = 0; i < n; ++i) {
      data.inputs(k, 1 + i) = r[4 + i];
      data.inputs(k, 1 + n + i) = r[4 + n + i];
      data.q(k, i) = r[4 + 2 * n + i];
      data.residual(k, i) = r[4 + 4 * n + i];
    }
    data.inputs(k, 2 * n + 1) = r[3];
  }
  return data;
}

Split SplitBySample(int rows, double test_fraction, unsigned seed) {
  std::vector<int> order(rows);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  const int test = static_cast<int>(std::round(test_fraction * rows));
  Split split;
  split.test.assign(order.begin(), order.begin() + test);
  split.train.assign(order.begin() + test, order.end());
  std::sort(split.test.begin(), split.test.end());
  std::sort(split.train.begin(), split.train.end());
  return split;
}

Split SplitByTrajectory(const std::vector<int>& trajectory, double test_fraction, unsigned seed) {
  std::vector<int> ids = trajectory;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::mt19937 rng(seed);
  std::shuffle(ids.begin(), ids.end(), rng);
  const int test = static_cast<int>(std::round(test_fraction * ids.size()));
  const std::set<int> test_ids(ids.begin(), ids.begin() + test);
  Split split;
  for (int k = 0; k < static_cast<int>(trajectory.size()); ++k) {
    (test_ids.count(trajectory[k]) ? split.test : split.train).push_back(k);
  }
  return split;
}

}  // namespace ecotraj::learning
