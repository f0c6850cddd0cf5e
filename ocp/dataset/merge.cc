#include "ecotraj/ocp/dataset/merge.h"

#include "ecotraj/ocp/dataset/dataset_error.h"
#include "ecotraj/ocp/dataset/partial_store.h"

namespace ecotraj::ocp {

void MergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  // Every shard holds a partial run of one and the same dataset (byte-equal manifests).
  std::string manifest;
  for (const std::string& shard : shard_dirs) {
    const std::string text = PartialStore(shard).ManifestText();
    if (manifest.empty()) manifest = text;
    if (text != manifest) throw DatasetError("shard '" + shard + "' is of another dataset");
  }
  const PartialStore target(out_dir);
  if (target.HasManifest() && target.ManifestText() != manifest) {
    throw DatasetError("'" + out_dir + "' holds a partial run of another dataset than the shards");
  }
  target.Create();
  for (const std::string& shard : shard_dirs) {
    const PartialStore source(shard);
    for (const std::string& name : source.TrajectoryFiles()) target.CopyFrom(source, name);
  }
  if (!manifest.empty()) target.WriteManifestText(manifest);
}

}  // namespace ecotraj::ocp
