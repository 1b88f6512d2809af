# tools/train: `lsre train` on libtorch: the frame cache, the
# sequence loader, stage 1 (world model), stage 2 (classifier), calibration
# of the hysteresis, checkpoints and export. Built with LSRE_WITH_TORCH.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
find_package(nlohmann_json 3 REQUIRED)
add_library(lsre_train
  src/calibration.cpp
  src/classifier_stage.cpp
  src/frame_cache.cpp
  src/latent_filter.cpp
  src/observed_labels.cpp
  src/pixel_probe.cpp
  src/sequence_loader.cpp
  src/trainer.cpp
  src/world_model_stage.cpp)
add_library(lsre::train ALIAS lsre_train)
target_include_directories(lsre_train PUBLIC include)
target_include_directories(lsre_train SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lsre_train PUBLIC lsre::dataset lsre::eval lsre::torch_models nlohmann_json::nlohmann_json
  PRIVATE lsre::hal_camera opencv_core opencv_imgproc lsre::project_flags)
