// Fuzz target: model files (learning/model_file.h, nn_ensemble.h, gp_regressor.h), loaded with
// LoadAnyModel from a file holding the input. A file is checksummed, so edits are refused before
// the payload is read; to reach the payload's validation, an input that is a JSON object with a
// "model" member is loaded a second time with its checksum recomputed. Refusals are
// ModelFileError.
#include "ecotraj/dynamics/base/hash.h"
#include "ecotraj/learning/model_file.h"
#include "ecotraj/learning/planner/model_loading.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using Json = ecotraj::learning::model_file::Json;
  static const ecotraj::fuzz::ScratchFile file("model.json");
  const std::string bytes = ecotraj::fuzz::Bytes(data, size);
  ecotraj::fuzz::RefusalsAreExpected([&] { ecotraj::learning::LoadAnyModel(file.Write(bytes)); });

  Json doc;
  try {
    doc = Json::parse(bytes);
  } catch (const Json::exception&) {
    return 0;
  }
  if (!doc.is_object() || !doc.contains("model")) return 0;
  doc["checksum"] = ecotraj::HashBytes(doc["model"].dump());
  ecotraj::fuzz::RefusalsAreExpected(
      [&] { ecotraj::learning::LoadAnyModel(file.Write(doc.dump())); });
  return 0;
}
