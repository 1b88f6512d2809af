# models/torch/: the libtorch modules (training and the engines' reference).
add_library(lsre_torch_models src/training_heads.cpp src/world_model.cpp)
add_library(lsre::torch_models ALIAS lsre_torch_models)
target_include_directories(lsre_torch_models PUBLIC include)
target_link_libraries(lsre_torch_models PUBLIC lsre::models ${TORCH_LIBRARIES} PRIVATE lsre::project_flags)
