# _ploc_baselines: the LBVH, HLBVH and ATRBVH baselines in C++ with OpenMP, one nanobind module
# that native/__init__.py loads. build.mk (beside this file) drives it from `make test`.
cmake_minimum_required(VERSION 3.24)
project(ploc_baselines LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(PLOC_BASELINES_MODULE_DIR "${CMAKE_BINARY_DIR}/modules" CACHE PATH "where the module goes")

find_package(OpenMP REQUIRED)
find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_ploc_baselines NB_STATIC src/module.cpp)
# The numpy baselines' float32 exactly as written: no FMA contraction, no fast math.
target_compile_options(_ploc_baselines PRIVATE -O3 -ffp-contract=off -fno-fast-math -fno-finite-math-only
                                               -Wall -Wextra)
target_link_libraries(_ploc_baselines PRIVATE OpenMP::OpenMP_CXX)
set_target_properties(_ploc_baselines PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${PLOC_BASELINES_MODULE_DIR}")
