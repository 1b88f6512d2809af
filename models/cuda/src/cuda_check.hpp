// Checking every CUDA call: at load time a failure throws CudaError naming the
// call and what it was for; inside a tick (noexcept) it is reported as false.
// Private to models/cuda.
#pragma once

#include <cuda_runtime.h>

#include <string>

#include "lsre/models/cuda_engine.hpp"

namespace lsre::models::cuda {

inline void check(cudaError_t status, const char* call) {
  if (status != cudaSuccess) throw CudaError(std::string(call) + ": " + cudaGetErrorString(status));
}

}  // namespace lsre::models::cuda
