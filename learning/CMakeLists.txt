# Residual regressors (NN ensembles, sparse GPs) and their model files. The planner
# (planner/, ecotraj::planner) and active learning (active_learning/, ecotraj::active_learning)
# are sub-modules above this library.
ecotraj_add_library(learning
  SOURCES mlp.cc model_file.cc nn_ensemble.cc nn_trainer.cc residual_dataset.cc
          residual_network.cc gp_regressor.cc svgp.cc matmul.cc
  PUBLIC ecotraj::dataset
  PRIVATE Ceres::ceres nlohmann_json::nlohmann_json)
ecotraj_install_headers(learning EXCLUDE model_file.h planner active_learning)

add_subdirectory(planner)
add_subdirectory(active_learning)
