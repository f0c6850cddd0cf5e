// The JSON form of a dataset's records and identity (internal: shared by meta_file.cc and
// partial_store.cc, so that a partial entry and a meta.json entry are the same object).
#pragma once

#include <nlohmann/json.hpp>

#include "ecotraj/ocp/dataset/identity.h"
#include "ecotraj/ocp/dataset/meta_file.h"

namespace ecotraj::ocp {

using Json = nlohmann::ordered_json;

/// The record's meta.json entry, keys in the order of TrajectoryRecord's comment.
Json ToJson(const TrajectoryRecord& record);
/// The inverse of ToJson; a real stored as null (NaN or infinite) reads as NaN. Throws
/// nlohmann::json exceptions for missing or mistyped keys.
TrajectoryRecord TrajectoryRecordFromJson(const Json& entry);

Json ToJson(const DatasetIdentity& identity);
DatasetIdentity IdentityFromJson(const Json& j);

}  // namespace ecotraj::ocp
