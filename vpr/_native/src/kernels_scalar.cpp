// Scalar build of kernels_impl.hpp with the portable vector traits (baseline compile flags).
#include "kernels.hpp"
#include "simd_scalar.hpp"
#include "kernels_impl.hpp"

namespace pn {

const Ops& ops_scalar() { return kernel_ops<SimdScalar>(); }

}  // namespace pn
