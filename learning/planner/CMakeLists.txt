# The real-time planner (ecotraj::planner): candidates from a trained regressor, their energy
# scores, the polish, the refine step and model-file loading; one concept per file.
ecotraj_add_library(planner
  SOURCES candidate_trajectory.cc energy_score.cc ensemble_predictor.cc gp_sample_paths.cc
          model_loading.cc plan_limits.cc planner.cc planner_options.cc polish.cc refine.cc
  PUBLIC ecotraj::learning
  PRIVATE nlohmann_json::nlohmann_json)
ecotraj_install_headers(learning/planner)
