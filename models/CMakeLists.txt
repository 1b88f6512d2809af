# models/: the LSRE model (DESIGN.md sections 4 and 5): architecture, model
# file, engines, rollout, hysteresis and Monitor. May use rt/ only.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)

add_library(lsre_models
  src/architecture.cpp
  src/model_file.cpp
  src/model_metadata.cpp
  src/safetensors.cpp)
add_library(lsre::models ALIAS lsre_models)
target_include_directories(lsre_models PUBLIC include)
target_link_libraries(lsre_models
  PUBLIC lsre::rt Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json lsre::project_flags)
