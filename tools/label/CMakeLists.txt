# tools/label: VLM key-frame labelling behind `lsre label` (issue 4): key
# frames and their propagation, the emulated teacher for simulated clips.
find_package(nlohmann_json 3 REQUIRED)
add_library(lsre_label src/emulated_teacher.cpp src/key_frames.cpp)
add_library(lsre::label ALIAS lsre_label)
target_include_directories(lsre_label PUBLIC include)
target_link_libraries(lsre_label PUBLIC lsre::dataset nlohmann_json::nlohmann_json PRIVATE lsre::sim lsre::project_flags)
