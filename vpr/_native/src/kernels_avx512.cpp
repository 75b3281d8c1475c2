// avx512 build of kernels_impl.hpp with the avx512 vector traits (this file's compile flags are set in
// CMakeLists.txt). Off x86 it is a second scalar build that is never selected (cpu_has is false).
#include "kernels.hpp"
#if defined(__x86_64__) || defined(__i386__)
#include "simd_avx512.hpp"
using IsaTraits = pn::SimdAvx512;
#else
#include "simd_scalar.hpp"
using IsaTraits = pn::SimdScalar;
#endif
#include "kernels_impl.hpp"

namespace pn {

const Ops& ops_avx512() { return kernel_ops<IsaTraits>(); }

}  // namespace pn
