// Merging shard directories: each shard (GenerateDataset with GenerateOptions::shard_index i of
// shard_count N, generate.h) leaves its finished trajectories in its partial store
// (partial_store.h). MergeShards copies them into one directory's store; GenerateDataset on
// that directory then writes samples.csv and meta.json without recomputing what the shards
// finished (and computes whatever they did not).
#pragma once

#include <string>
#include <vector>

namespace ecotraj::ocp {

/// Copies the finished trajectories of `shard_dirs` into `out_dir`'s partial store. Throws
/// DatasetError when a shard holds no partial run, the shards are of different datasets, or
/// `out_dir` holds a partial run of another dataset; nothing is copied then.
void MergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

}  // namespace ecotraj::ocp
