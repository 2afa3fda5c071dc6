# PLOC on CCCL: one source, two backends.
#   ploc_native  the pipeline compiled by the host compiler with Thrust's OpenMP device system
#   ploc_cuda    the same pipeline compiled by nvcc for PLOC_CUDA_ARCHS (PLOC_CUDA=ON)
# and for each a C++ example that uses the API without Python and, where Python's headers and
# nanobind are found, a nanobind module (_ploc_native, _ploc_cuda) that gpu/cuda/native.py loads.
# gpu/cuda/build.mk drives this from `make test`; a machine without Python builds the libraries
# and the examples alone.
cmake_minimum_required(VERSION 3.24)
project(ploc_cuda LANGUAGES CXX)

option(PLOC_CUDA "also build the CUDA backend (needs nvcc; no GPU needed to compile)" OFF)
option(PLOC_PYTHON "build the Python modules (needs Python's headers and nanobind; skipped when absent)" ON)
set(PLOC_CCCL_INCLUDE "" CACHE PATH "CCCL headers (thrust/, cub/, cuda/)")
set(PLOC_MODULE_DIR "${CMAKE_BINARY_DIR}/modules" CACHE PATH "where the Python extension modules go")
set(PLOC_MARCH "native" CACHE STRING "-march for the native backend (\"\" for the compiler's default)")
# The GPUs the CUDA backend carries code for: N is sm_N machine code, N-virtual compute_N PTX
# (which later GPUs compile when loading). The default covers A100 (80), H100/H200 (90) and
# later; -DPLOC_CUDA_ARCHS=90 builds sm_90 alone, about half the compile (the device check).
set(PLOC_CUDA_ARCHS "80;90;90-virtual" CACHE STRING "CUDA architectures: N (sm_N) or N-virtual (compute_N PTX)")

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(OpenMP REQUIRED)
set(PLOC_MODULES OFF)
if(PLOC_PYTHON)
  find_package(Python 3.10 COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                    OUTPUT_VARIABLE nanobind_ROOT ERROR_QUIET)
    find_package(nanobind CONFIG QUIET)
  endif()
  if(Python_FOUND AND NOT PLOC_CCCL_INCLUDE)
    # No CCCL given (a wheel build): the headers of PyPI's nvidia-cuda-cccl, a build requirement.
    execute_process(COMMAND "${Python_EXECUTABLE}" -c
      "import importlib.util as u, pathlib as p; s = u.find_spec('nvidia'); print(next((str(d / 'cu13/include/cccl') for d in map(p.Path, s.submodule_search_locations) if (d / 'cu13/include/cccl').is_dir()), '') if s else '')"
      OUTPUT_VARIABLE PLOC_CCCL_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    message(STATUS "ploc: CCCL from nvidia-cuda-cccl: ${PLOC_CCCL_INCLUDE}")
  endif()
  if(Python_FOUND AND nanobind_FOUND)
    set(PLOC_MODULES ON)
  else()
    message(STATUS "ploc: no Python headers or no nanobind: building the C++ libraries and examples only")
  endif()
endif()

# No symbol of a backend leaves its module: each Python module exports PyInit_ alone (the
# static libraries' own symbols are hidden and not re-exported), so _ploc_native and _ploc_cuda,
# whose ploc::Context and friends differ in layout, never offer one another a definition.
# (system.h also gives each backend its own inline namespace, for programs that link both.)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_CUDA_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
function(ploc_module name library)
  nanobind_add_module(${name} NB_STATIC src/module.cpp)
  target_compile_definitions(${name} PRIVATE PLOC_MODULE=${name})
  target_link_libraries(${name} PRIVATE ${library})
  target_link_options(${name} PRIVATE "LINKER:--exclude-libs,ALL")
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${PLOC_MODULE_DIR}")
endfunction()

# Bit exactness: float32 exactly as written, no FMA contraction, no fast math (docs/design.md §3).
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

if(PLOC_MODULES)
  ploc_module(_ploc_native ploc_native)
endif()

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
  # Its users (g++-compiled) open the namespace nvcc compiled it in, ploc::cuda (system.h).
  target_compile_definitions(ploc_cuda PUBLIC PLOC_BACKEND_CUDA=1)
  target_include_directories(ploc_cuda SYSTEM PUBLIC "${PLOC_CCCL_INCLUDE}")
  # PLOC_CUDA_ARCHS in CMake's spelling: a bare N becomes N-real (machine code only).
  set(PLOC_CUDA_ARCHITECTURES "")
  foreach(arch IN LISTS PLOC_CUDA_ARCHS)
    if(arch MATCHES "^[0-9]+[af]?$")
      list(APPEND PLOC_CUDA_ARCHITECTURES "${arch}-real")
    elseif(arch MATCHES "^[0-9]+[af]?-(real|virtual)$")
      list(APPEND PLOC_CUDA_ARCHITECTURES "${arch}")
    else()
      message(FATAL_ERROR "PLOC_CUDA_ARCHS: '${arch}' is not N or N-virtual (e.g. 80;90;90-virtual)")
    endif()
  endforeach()
  message(STATUS "ploc: CUDA architectures ${PLOC_CUDA_ARCHITECTURES}")
  set_target_properties(ploc_cuda PROPERTIES CUDA_ARCHITECTURES "${PLOC_CUDA_ARCHITECTURES}"
                                             CUDA_STANDARD 17 CUDA_RUNTIME_LIBRARY Static)
  # IEEE float32 on the device: no FMA contraction, IEEE division and square root, denormals kept.
  target_compile_options(ploc_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:-O3 -fmad=false -prec-div=true -prec-sqrt=true -ftz=false
                               -Xcompiler=-ffp-contract=off,-fno-fast-math -Xptxas=-O3>)
  target_include_directories(ploc_cuda SYSTEM PUBLIC "${PLOC_CUDA_ROOT}/include")
  target_link_libraries(ploc_cuda PUBLIC "${PLOC_CUDART_STATIC}" Threads::Threads ${CMAKE_DL_LIBS} rt)

  if(PLOC_MODULES)
    ploc_module(_ploc_cuda ploc_cuda)
  endif()

  add_executable(ploc_example_cuda examples/build_bvh.cpp)
  target_link_libraries(ploc_example_cuda PRIVATE ploc_cuda)
  set_target_properties(ploc_example_cuda PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PLOC_MODULE_DIR}")
endif()

# A wheel (`pip install .`, `pip wheel .`): scikit-build-core runs this file and installs the native
# module into the package, beside gpu/cuda/native.py (pyproject.toml, [tool.scikit-build]).
if(SKBUILD AND PLOC_MODULES)
  install(TARGETS _ploc_native LIBRARY DESTINATION ploc/gpu/cuda)
  if(PLOC_CUDA)
    install(TARGETS _ploc_cuda LIBRARY DESTINATION ploc/gpu/cuda)
  endif()
endif()
