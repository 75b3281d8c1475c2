// avx2 build of kernels_impl.hpp (compile flags for this file are set in CMakeLists.txt).
#if defined(__x86_64__) || defined(__i386__)
#define PN_ISA_AVX2 1  // otherwise this TU is a second scalar build, never selected
#endif
#define PN_NS isa_avx2
#include "kernels_impl.hpp"

namespace pn {

const Ops& ops_avx2() {
    static const Ops ops{"avx2", &isa_avx2::prepare, &isa_avx2::planes, &isa_avx2::search_p, &isa_avx2::compass};
    return ops;
}

}  // namespace pn
