# Residual datasets (target ecotraj::dataset, namespace ecotraj::ocp), between the oracle and
# learning. One concept per header:
#   config.h          dataset configs (JSON): grid axes, requirements, evaluation sets
#   coordinate_map.h  grid coordinates to joints (joint grids, the UR Cartesian grid through IK)
#   grid.h            the training grid of a config
#   evaluation_set.h  seeded inside/outside evaluation sets
#   sampling.h        a solved task sampled into rows
#   samples_file.h    samples.csv: the one row writer and reader, the data hash's text
#   meta_file.h       meta.json: per-trajectory records, counts; the one writer and reader
#   identity.h        what makes two datasets the same (config, robot files, tasks)
#   partial_store.h   DIR/.partial/: finished trajectories of a run (resume, shards)
#   generate.h        GenerateDataset: parallel solves into the partial store, then the files
#   merge.h           merging shard directories
#   dataset_error.h   DatasetError
# meta_json.h and read_text.h are internal (not installed).
ecotraj_add_library(dataset
  SOURCES config.cc coordinate_map.cc evaluation_set.cc generate.cc grid.cc identity.cc
          merge.cc meta_file.cc meta_json.cc partial_store.cc read_text.cc samples_file.cc
          sampling.cc
  PUBLIC ecotraj::ocp
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(ecotraj_dataset PRIVATE ECOTRAJ_VERSION_STRING="${PROJECT_VERSION}")

add_subdirectory(mpi)
