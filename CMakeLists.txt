cmake_minimum_required(VERSION 3.18...3.31)
project(panonav_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

file(GLOB NATIVE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/vpr/_native/src/*.cpp")
nanobind_add_module(_kernels NB_STATIC ${NATIVE_SOURCES})
# -ffp-contract=off: no fused multiply-adds, so the scalar, AVX2 and AVX-512 builds of
# kernels_impl.hpp give bit-identical float results (the ISA is chosen at run time).
target_compile_options(_kernels PRIVATE -O3 -fno-math-errno -ffp-contract=off)

# Per-ISA translation units with their own target flags; everything else stays baseline x86-64.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/vpr/_native/src/kernels_avx2.cpp"
    PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mbmi2")
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/vpr/_native/src/kernels_avx512.cpp"
    PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx2;-mfma;-mbmi2;-mprefer-vector-width=512")
endif()
install(TARGETS _kernels LIBRARY DESTINATION vpr/_native)
