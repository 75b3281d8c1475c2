// avx512 build of kernels_impl.hpp (compile flags for this file are set in CMakeLists.txt).
#if defined(__x86_64__) || defined(__i386__)
#define PN_ISA_AVX512 1  // otherwise this TU is a second scalar build, never selected
#endif
#define PN_NS isa_avx512
#include "kernels_impl.hpp"

namespace pn {

const Ops& ops_avx512() {
    static const Ops ops{"avx512", &isa_avx512::prepare, &isa_avx512::planes, &isa_avx512::search_p, &isa_avx512::compass};
    return ops;
}

}  // namespace pn
