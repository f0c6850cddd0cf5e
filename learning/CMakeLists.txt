add_library(ecotraj_learning
  mlp.cc
  model_file.cc
  nn_ensemble.cc
  nn_trainer.cc
  residual_dataset.cc
  residual_network.cc
  gp_regressor.cc
  svgp.cc
  planner.cc
  matmul.cc
  quintic_hermite.cc
  active_learning.cc
)
add_library(ecotraj::learning ALIAS ecotraj_learning)
target_include_directories(ecotraj_learning PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ecotraj_learning
  PUBLIC ecotraj::ocp
  PRIVATE Ceres::ceres nlohmann_json::nlohmann_json ecotraj::warnings)
