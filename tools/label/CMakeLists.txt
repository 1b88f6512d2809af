# tools/label: key-frame labelling behind `lsre label`: key frames
# and their propagation, the emulated teacher for simulated clips, and the VLM
# client for recorded drives (OpenAI-compatible chat completions over libcurl).
find_package(nlohmann_json 3 REQUIRED)
find_package(CURL REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(lsre_label
  src/answer_cache.cpp
  src/base64.cpp
  src/chat_completions_client.cpp
  src/dataset_teacher.cpp
  src/emulated_teacher.cpp
  src/key_frames.cpp
  src/prompt_template.cpp
  src/retry_policy.cpp
  src/vlm_answer.cpp
  src/vlm_config.cpp
  src/vlm_labelling.cpp
  src/vlm_request.cpp
  src/vlm_teacher.cpp)
add_library(lsre::label ALIAS lsre_label)
target_include_directories(lsre_label PUBLIC include)
target_include_directories(lsre_label SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lsre_label PUBLIC lsre::dataset lsre::sim nlohmann_json::nlohmann_json CURL::libcurl
  PRIVATE lsre::config lsre::models lsre::hal_camera opencv_core opencv_imgproc opencv_imgcodecs lsre::project_flags)
