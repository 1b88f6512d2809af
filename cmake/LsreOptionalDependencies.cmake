# Optional parts of lsre (docs/architecture.md section 2): each option defaults to ON when
# its dependency is found and OFF otherwise; asking for ON without the
# dependency stops the configure step with the package to install.

find_package(Torch QUIET)
option(LSRE_WITH_TORCH "Build training, parity tests and the libtorch benchmark peer" ${Torch_FOUND})
if(LSRE_WITH_TORCH AND NOT Torch_FOUND)
  message(FATAL_ERROR "LSRE_WITH_TORCH=ON but libtorch was not found: install libtorch-dev")
endif()

# The build machines have the CUDA toolkit under /usr/local/cuda without it
# being on PATH; point CMake's compiler search at it when nothing else does.
if(NOT DEFINED CMAKE_CUDA_COMPILER AND NOT DEFINED ENV{CUDACXX} AND EXISTS /usr/local/cuda/bin/nvcc)
  set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc CACHE FILEPATH "CUDA compiler")
endif()
include(CheckLanguage)
check_language(CUDA)
if(CMAKE_CUDA_COMPILER)
  set(lsre_cuda_found ON)
else()
  set(lsre_cuda_found OFF)
endif()
option(LSRE_WITH_CUDA "Build the CUDA engine" ${lsre_cuda_found})
if(LSRE_WITH_CUDA AND NOT lsre_cuda_found)
  message(FATAL_ERROR "LSRE_WITH_CUDA=ON but no working CUDA compiler was found (set CUDACXX)")
endif()
if(LSRE_WITH_CUDA)
  enable_language(CUDA)
  # CMake 3.25 knows no C++20 flag for nvcc 13; without one, every target
  # that links a C++20 library is refused ("requires the language dialect CUDA20").
  set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
  set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
  set(CMAKE_CUDA_STANDARD 20)
endif()

function(lsre_print_summary)
  message(STATUS "")
  message(STATUS "lsre ${PROJECT_VERSION} configuration")
  message(STATUS "  build type        ${CMAKE_BUILD_TYPE}")
  message(STATUS "  -march            ${LSRE_ARCH}")
  message(STATUS "  sanitizer         ${LSRE_SANITIZE}")
  message(STATUS "  LSRE_WITH_TORCH   ${LSRE_WITH_TORCH}")
  message(STATUS "  LSRE_WITH_CUDA    ${LSRE_WITH_CUDA} ${CMAKE_CUDA_COMPILER}")
  message(STATUS "  Google Benchmark  ${benchmark_FOUND}")
  message(STATUS "  Boost (bench peer) ${Boost_FOUND}")
  message(STATUS "")
endfunction()
