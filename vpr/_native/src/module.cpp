// Placeholder entry point of the private native extension; the kernels are added beside it.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
namespace nb = nanobind;

NB_MODULE(_kernels, m) {
    m.doc() = "panonav private native kernels (Visual Compass / MinWarping)";
    m.def("cpu_features", []() { return std::string("scalar"); });
}
