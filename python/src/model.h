// ecotraj.Model: a regressor held in memory (trained, or read from a model file).
#pragma once

#include "ecotraj/learning/planner/model_loading.h"
#include "ecotraj/python/src/bindings.h"

namespace ecotraj::python {

struct Model {
  learning::AnyModel any;
  py::object report = py::none();  ///< the training report (a dict), None when loaded
};

}  // namespace ecotraj::python
