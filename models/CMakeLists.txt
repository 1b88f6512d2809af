# models/: the LSRE model (docs/architecture.md sections 4 and 5): architecture, model
# file, engines, rollout, hysteresis and Monitor. May use rt/ only.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)

add_library(lsre_models
  src/architecture.cpp
  src/channel_last_conv.cpp
  src/cpu_engine.cpp
  src/model_file.cpp
  src/model_metadata.cpp
  src/monitor.cpp
  src/packed_linear.cpp
  src/rollout.cpp
  src/safetensors.cpp
  src/sha256.cpp
  src/view_resizer.cpp)
add_library(lsre::models ALIAS lsre_models)
target_include_directories(lsre_models PUBLIC include)
target_link_libraries(lsre_models
  PUBLIC lsre::rt Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json OpenSSL::Crypto lsre::project_flags)

if(LSRE_WITH_TORCH)
  add_subdirectory(torch)
endif()
if(LSRE_WITH_CUDA)
  add_subdirectory(cuda)
endif()
# GCC 12 reports (maybe-)uninitialized inside its own AVX-512 intrinsics when
# Eigen inlines them (GCC bug 105593, a false positive): silenced for the engine only.
# -O3 for the kernels and the engine's element-wise loops (at -O2 GCC 12 vectorises only the cheapest loops).
set_source_files_properties(src/cpu_engine.cpp PROPERTIES COMPILE_OPTIONS "-O3;-Wno-maybe-uninitialized;-Wno-uninitialized")
set_source_files_properties(src/channel_last_conv.cpp src/packed_linear.cpp src/view_resizer.cpp PROPERTIES COMPILE_OPTIONS "-O3")
