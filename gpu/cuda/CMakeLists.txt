# PLOC on CCCL: one source, two backends.
#   ploc_native  the pipeline compiled by the host compiler with Thrust's OpenMP device system
#   ploc_cuda    the same pipeline compiled by nvcc for sm_80, sm_90 and PTX (PLOC_CUDA=ON)
# and for each a nanobind module (_ploc_native, _ploc_cuda) that gpu/cuda/native.py loads, and a
# C++ example that uses the API without Python. gpu/cuda/build.mk drives this from `make test`.
cmake_minimum_required(VERSION 3.24)
project(ploc_cuda LANGUAGES CXX)

option(PLOC_CUDA "also build the CUDA backend (needs nvcc; no GPU needed to compile)" OFF)
set(PLOC_CCCL_INCLUDE "" CACHE PATH "CCCL headers (thrust/, cub/, cuda/)")
set(PLOC_MODULE_DIR "${CMAKE_BINARY_DIR}/modules" CACHE PATH "where the Python extension modules go")
set(PLOC_MARCH "native" CACHE STRING "-march for the native backend (\"\" for the compiler's default)")

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(OpenMP REQUIRED)
find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Bit exactness: float32 exactly as written, no FMA contraction, no fast math (design section 3).
set(PLOC_EXACT_CXX -O3 -ffp-contract=off -fno-fast-math -fno-finite-math-only -Wall -Wextra)
if(PLOC_MARCH)
  list(APPEND PLOC_EXACT_CXX "-march=${PLOC_MARCH}")
endif()

add_library(ploc_native STATIC src/build_native.cpp)
target_include_directories(ploc_native PUBLIC include)
target_include_directories(ploc_native SYSTEM PUBLIC "${PLOC_CCCL_INCLUDE}")
target_compile_definitions(ploc_native PUBLIC THRUST_DEVICE_SYSTEM=THRUST_DEVICE_SYSTEM_OMP
                                              THRUST_HOST_SYSTEM=THRUST_HOST_SYSTEM_CPP)
target_compile_options(ploc_native PRIVATE ${PLOC_EXACT_CXX})
target_link_libraries(ploc_native PUBLIC OpenMP::OpenMP_CXX)

nanobind_add_module(_ploc_native NB_STATIC src/module.cpp)
target_compile_definitions(_ploc_native PRIVATE PLOC_MODULE=_ploc_native)
target_link_libraries(_ploc_native PRIVATE ploc_native)
set_target_properties(_ploc_native PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${PLOC_MODULE_DIR}")

add_executable(ploc_example examples/build_bvh.cpp)
target_link_libraries(ploc_example PRIVATE ploc_native)
target_compile_options(ploc_example PRIVATE -O2 -Wall -Wextra)
set_target_properties(ploc_example PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PLOC_MODULE_DIR}")

enable_testing()
add_test(NAME ploc_example_grid COMMAND ploc_example)

if(PLOC_CUDA)
  enable_language(CUDA)
  # The toolkit is PyPI's (nvidia-cuda-nvcc, -runtime, -crt, -cccl, nvidia-nvvm): one folder with
  # bin/, include/ and lib/ but no libcudart.so symlink, so FindCUDAToolkit does not apply;
  # link the static runtime from beside nvcc (lib/ there, lib64/ in a system toolkit).
  get_filename_component(PLOC_CUDA_ROOT "${CMAKE_CUDA_COMPILER}" DIRECTORY)
  get_filename_component(PLOC_CUDA_ROOT "${PLOC_CUDA_ROOT}" DIRECTORY)
  find_library(PLOC_CUDART_STATIC NAMES cudart_static
               HINTS "${PLOC_CUDA_ROOT}/lib" "${PLOC_CUDA_ROOT}/lib64" "${PLOC_CUDA_ROOT}/targets/x86_64-linux/lib"
               REQUIRED NO_DEFAULT_PATH)
  find_package(Threads REQUIRED)
  add_library(ploc_cuda STATIC src/build_cuda.cu)
  target_include_directories(ploc_cuda PUBLIC include)
  target_include_directories(ploc_cuda SYSTEM PUBLIC "${PLOC_CCCL_INCLUDE}")
  # sm_80 (A100) and sm_90 (H100) machine code, plus compute_90 PTX for later GPUs.
  set_target_properties(ploc_cuda PROPERTIES CUDA_ARCHITECTURES "80-real;90-real;90-virtual"
                                             CUDA_STANDARD 17 CUDA_RUNTIME_LIBRARY Static)
  # IEEE float32 on the device: no FMA contraction, IEEE division and square root, denormals kept.
  target_compile_options(ploc_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:-O3 -fmad=false -prec-div=true -prec-sqrt=true -ftz=false
                               -Xcompiler=-ffp-contract=off,-fno-fast-math -Xptxas=-O3>)
  target_include_directories(ploc_cuda SYSTEM PUBLIC "${PLOC_CUDA_ROOT}/include")
  target_link_libraries(ploc_cuda PUBLIC "${PLOC_CUDART_STATIC}" Threads::Threads ${CMAKE_DL_LIBS} rt)

  nanobind_add_module(_ploc_cuda NB_STATIC src/module.cpp)
  target_compile_definitions(_ploc_cuda PRIVATE PLOC_MODULE=_ploc_cuda)
  target_link_libraries(_ploc_cuda PRIVATE ploc_cuda)
  set_target_properties(_ploc_cuda PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${PLOC_MODULE_DIR}")

  add_executable(ploc_example_cuda examples/build_bvh.cpp)
  target_link_libraries(ploc_example_cuda PRIVATE ploc_cuda)
  set_target_properties(ploc_example_cuda PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PLOC_MODULE_DIR}")
endif()
