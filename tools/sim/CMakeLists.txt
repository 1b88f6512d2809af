# tools/sim: the scenario simulator behind `lsre sim`: road and world,
# dynamics, the semantic rules, rendering with OpenCV, clip writing, the dataset presets.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
add_library(lsre_sim
  src/clip_writer.cpp
  src/dataset_preset.cpp
  src/dynamics.cpp
  src/perception_cues.cpp
  src/plan_branch.cpp
  src/preview.cpp
  src/renderer.cpp
  src/road.cpp
  src/rules.cpp
  src/scenario.cpp)
add_library(lsre::sim ALIAS lsre_sim)
target_include_directories(lsre_sim PUBLIC include)
# The same bytes on any machine for the same seed: no fused multiply-adds,
# which -march=native would otherwise use where the CPU has them.
target_compile_options(lsre_sim PRIVATE -ffp-contract=off)
target_include_directories(lsre_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lsre_sim PUBLIC lsre::hal_can opencv_core PRIVATE opencv_imgproc opencv_imgcodecs
  nlohmann_json::nlohmann_json lsre::project_flags)
