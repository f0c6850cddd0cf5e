#include "ecotraj/ocp/dataset/partial_store.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <utility>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/meta_json.h"
#include "ecotraj/ocp/dataset/read_text.h"
#include "ecotraj/ocp/dataset/samples_file.h"

namespace ecotraj::ocp {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPartialDir = ".partial";
constexpr const char* kManifest = "manifest.json";

// Whether `name` is a file the store writes: the manifest, traj_NNNNNN.csv / .json, or the
// temporary file of an interrupted atomic write of one of them (".NAME.tmp.PID.K").
bool IsStoreFile(const std::string& name) {
  auto ours = [](const std::string& n) {
    if (n == kManifest) return true;
    const bool json = n.size() == 16 && n.compare(11, 5, ".json") == 0;
    const bool csv = n.size() == 15 && n.compare(11, 4, ".csv") == 0;
    if (!(json || csv) || n.compare(0, 5, "traj_") != 0) return false;
    return std::all_of(n.begin() + 5, n.begin() + 11, [](char c) { return c >= '0' && c <= '9'; });
  };
  if (ours(name)) return true;
  const size_t tmp = name.find(".tmp.");
  return name.size() > 1 && name[0] == '.' && tmp != std::string::npos &&
         ours(name.substr(1, tmp - 1));
}

}  // namespace

PartialStore::PartialStore(std::string dataset_dir) : dataset_dir_(std::move(dataset_dir)) {}

std::string PartialStore::directory() const {
  return (fs::path(dataset_dir_) / kPartialDir).string();
}

std::string PartialStore::FilePath(int index, const char* ext) const {
  char name[64];
  std::snprintf(name, sizeof name, "traj_%06d.%s", index, ext);
  return (fs::path(directory()) / name).string();
}

void PartialStore::Create() const {
  std::error_code ec;
  fs::create_directories(directory(), ec);
  if (!fs::is_directory(directory())) {
    throw DatasetError("cannot create output directory '" + dataset_dir_ + "'" +
                       (ec ? ": " + ec.message() : ""));
  }
}

void PartialStore::CheckOwnership() const {
  const fs::path dir(directory());
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (ec || !fs::exists(st)) return;
  if (!fs::is_directory(st)) {
    throw DatasetError("'" + dir.string() +
                       "' exists and is not a directory made by ecotraj; remove it or choose "
                       "another --out");
  }
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!IsStoreFile(name) || !entry.is_regular_file()) {
      throw DatasetError("'" + dir.string() + "' holds '" + name +
                         "', which ecotraj did not write; nothing is removed or overwritten "
                         "there: move it away or choose another --out");
    }
  }
}

void PartialStore::Open(const DatasetIdentity& identity) const {
  CheckOwnership();
  Create();
  const std::string manifest_path = (fs::path(directory()) / kManifest).string();
  if (!HasManifest()) {
    WriteFileAtomically(manifest_path, ToJson(identity).dump(2) + "\n");
    return;
  }
  Json manifest;
  try {
    manifest = Json::parse(ReadText(manifest_path, "manifest"));
  } catch (const std::exception& e) {
    throw DatasetError("'" + manifest_path + "' is corrupted: " + e.what());
  }
  if (manifest != ToJson(identity)) {
    throw DatasetError("'" + dataset_dir_ +
                       "' holds a partial run of another dataset (different "
                       "config, robot files or grid); choose another --out or remove it");
  }
}

bool PartialStore::HasManifest() const { return fs::exists(fs::path(directory()) / kManifest); }

std::string PartialStore::ManifestText() const {
  if (!HasManifest()) {
    throw DatasetError("'" + dataset_dir_ + "' holds no partial run (no manifest)");
  }
  return ReadText((fs::path(directory()) / kManifest).string(), "manifest");
}

void PartialStore::WriteManifestText(const std::string& text) const {
  WriteFileAtomically((fs::path(directory()) / kManifest).string(), text);
}

void PartialStore::Write(const TrajectoryRecord& record, const std::string& rows) const {
  // Rows first, then the entry: the entry's presence marks the trajectory as finished.
  if (record.ok()) WriteFileAtomically(FilePath(record.traj, "csv"), rows);
  Json entry = ToJson(record);
  entry["ok"] = record.ok();
  WriteFileAtomically(FilePath(record.traj, "json"), entry.dump() + "\n");
}

bool PartialStore::Read(int index, int nv, TrajectoryRecord* record, std::string* rows,
                        std::string* warning) const {
  const std::string json_path = FilePath(index, "json");
  if (!fs::exists(json_path)) return false;
  try {
    Json entry = Json::parse(ReadText(json_path, "partial file"));
    if (!entry.is_object() || !entry.contains("ok") || !entry.contains("traj") ||
        entry["traj"].get<int>() != index) {
      throw DatasetError("missing fields");
    }
    const bool ok = entry["ok"].get<bool>();
    entry.erase("ok");
    if (!ok && !entry.contains("failure")) entry["failure"] = "failed";
    TrajectoryRecord read = TrajectoryRecordFromJson(entry);
    if (read.ok() != ok) throw DatasetError("\"ok\" contradicts the entry");
    std::string text;
    if (ok) {
      const std::string csv_path = FilePath(index, "csv");
      text = ReadText(csv_path, "partial file");
      const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
      if (lines != read.samples || text.empty() || text.back() != '\n') {
        throw DatasetError("has " + std::to_string(lines) + " rows, expected " +
                           std::to_string(read.samples));
      }
      // Every row has the header's columns and finite fields, and no line is empty.
      if (ParseSampleRows(text, nv, csv_path).size() != lines) {
        throw DatasetError("has an empty line");
      }
    }
    *record = std::move(read);
    *rows = std::move(text);
    return true;
  } catch (const std::exception& e) {
    *warning = "partial file for trajectory " + std::to_string(index) + " in '" + directory() +
               "' is corrupted (" + e.what() + "); recomputing it";
    return false;
  }
}

std::vector<std::string> PartialStore::TrajectoryFiles() const {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(directory())) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("traj_", 0) == 0) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  return names;
}

void PartialStore::CopyFrom(const PartialStore& other, const std::string& name) const {
  WriteFileAtomically((fs::path(directory()) / name).string(),
                      ReadText((fs::path(other.directory()) / name).string(), "partial file"));
}

void PartialStore::Remove() const {
  // Only what the store wrote; the folder goes only when that leaves it empty.
  std::error_code ec;
  const fs::path dir(directory());
  if (!fs::is_directory(fs::symlink_status(dir, ec))) return;
  std::vector<fs::path> ours;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (IsStoreFile(entry.path().filename().string()) && entry.is_regular_file()) {
      ours.push_back(entry.path());
    }
  }
  for (const fs::path& p : ours) fs::remove(p, ec);
  fs::remove(dir, ec);  // fails, harmlessly, when something else is in it
}

}  // namespace ecotraj::ocp
