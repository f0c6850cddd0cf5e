# Residual regressors (NN ensembles, sparse GPs), the real-time planner and active learning.
ecotraj_add_library(learning
  SOURCES mlp.cc model_file.cc nn_ensemble.cc nn_trainer.cc residual_dataset.cc
          residual_network.cc gp_regressor.cc svgp.cc planner.cc matmul.cc quintic_hermite.cc
          active_learning.cc
  PUBLIC ecotraj::dataset
  PRIVATE Ceres::ceres nlohmann_json::nlohmann_json)
ecotraj_install_headers(learning EXCLUDE model_file.h)
