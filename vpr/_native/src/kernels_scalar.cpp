// scalar build of kernels_impl.hpp (compile flags for this file are set in CMakeLists.txt).
#define PN_NS isa_scalar
#include "kernels_impl.hpp"

namespace pn {

const Ops& ops_scalar() {
    static const Ops ops{"scalar", &isa_scalar::prepare, &isa_scalar::planes, &isa_scalar::search_p, &isa_scalar::compass};
    return ops;
}

}  // namespace pn
