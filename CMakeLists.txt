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
target_compile_options(_kernels PRIVATE -O3 -fno-math-errno)
install(TARGETS _kernels LIBRARY DESTINATION vpr/_native)
