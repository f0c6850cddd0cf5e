# The dataset module (ocp/dataset/): one test per source, sharing dataset_test_util.h.
foreach(name config coordinate_map evaluation_set generate grid identity merge meta_file
             ownership partial_store samples_file sampling)
  ecotraj_add_test(dataset_${name}_test SOURCES ${name}_test.cc
                   LIBS ecotraj::dataset ecotraj::ocp ecotraj::dynamics nlohmann_json::nlohmann_json)
endforeach()
