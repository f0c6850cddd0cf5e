// The partial store of a dataset directory DIR: DIR/.partial/ holds what generation has finished
// so far, so that an interrupted run continues where it stopped and shard directories can be
// merged (merge.h).
//   manifest.json     the identity (identity.h) of the dataset being generated
//   traj_NNNNNN.csv   a finished trajectory's rows (samples_file.h; absent for a failed task)
//   traj_NNNNNN.json  its record (meta_file.h) with "ok"; written after the rows, so its presence
//                     marks the trajectory as finished
// NNNNNN is the task index. Every file is written atomically; a crash leaves at most a
// temporary file, which is ignored. The store is removed once DIR's files are written.
#pragma once

#include <string>
#include <vector>

#include "ecotraj/ocp/dataset/identity.h"
#include "ecotraj/ocp/dataset/meta_file.h"

namespace ecotraj::ocp {

class PartialStore {
 public:
  /// The store of the dataset directory `dataset_dir` (nothing is touched yet).
  explicit PartialStore(std::string dataset_dir);

  /// DIR/.partial
  std::string directory() const;

  /// Creates DIR/.partial/ (and DIR). Throws DatasetError "cannot create output directory".
  void Create() const;

  /// Throws DatasetError when DIR/.partial exists but is not a directory, or holds anything the
  /// store does not write (a file of another name, a folder, a link): a user's files there are
  /// never removed or overwritten.
  void CheckOwnership() const;

  /// Creates the store with the manifest of `identity`, or checks that the existing manifest is
  /// of `identity`. Throws DatasetError (CheckOwnership) when the directory holds foreign files,
  /// cannot be created, or the manifest is corrupted or of another dataset (the store is then
  /// left as it was).
  void Open(const DatasetIdentity& identity) const;

  bool HasManifest() const;
  /// The manifest's bytes. Throws DatasetError when there is none.
  std::string ManifestText() const;
  void WriteManifestText(const std::string& text) const;

  /// Stores a finished trajectory: `rows` (FormatSampleRows of its rows, empty when failed),
  /// then its record.
  void Write(const TrajectoryRecord& record, const std::string& rows) const;

  /// Reads finished trajectory `index` of a robot with `nv` joints into `record` and `rows`.
  /// Returns false when it is absent, and also when it is corrupted (unreadable entry, missing
  /// or malformed rows, a row count other than the record's), which `warning` then describes:
  /// it is to be recomputed.
  bool Read(int index, int nv, TrajectoryRecord* record, std::string* rows,
            std::string* warning) const;

  /// The names of the trajectory files (traj_*.csv, traj_*.json) present.
  std::vector<std::string> TrajectoryFiles() const;
  /// Copies the file `name` of `other`'s store into this one (atomically).
  void CopyFrom(const PartialStore& other, const std::string& name) const;

  /// Removes the files the store wrote, then the folder when that leaves it empty.
  void Remove() const;

 private:
  std::string FilePath(int index, const char* ext) const;

  std::string dataset_dir_;
};

}  // namespace ecotraj::ocp
