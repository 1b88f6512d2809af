# tools/dataset: clips and datasets on disk (docs/architecture.md section 6), shared by
# lsre label, train and eval.
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_library(lsre_dataset src/clip.cpp src/clip_check.cpp src/labels_csv.cpp src/parallel_run.cpp src/recordings.cpp
  src/shard.cpp src/splits.cpp)
add_library(lsre::dataset ALIAS lsre_dataset)
target_include_directories(lsre_dataset PUBLIC include)
target_link_libraries(lsre_dataset PUBLIC lsre::hal_can nlohmann_json::nlohmann_json
  PRIVATE opencv_core opencv_imgcodecs lsre::project_flags)
target_include_directories(lsre_dataset SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
