#include "ecotraj/dynamics/rnea_impl.h"

namespace ecotraj::dynamics {

template void ComputeRneaDerivatives<double>(const Model&, Data&, ConstRefVector<double>,
                                             ConstRefVector<double>, ConstRefVector<double>);

}  // namespace ecotraj::dynamics
