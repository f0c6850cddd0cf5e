# Active learning (ecotraj::active_learning): query the oracle where the planner is least
# certain, then update the regressor.
ecotraj_add_library(active_learning
  SOURCES active_learning.cc
  PUBLIC ecotraj::planner)
ecotraj_install_headers(learning/active_learning)
