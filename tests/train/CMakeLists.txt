# tests/train/: training (libtorch builds only).
if(LSRE_WITH_TORCH)
  add_executable(train_tests train_test.cpp)
  target_link_libraries(train_tests PRIVATE lsre::train lsre::label lsre::sim lsre::models opencv_core opencv_imgcodecs
    opencv_imgproc GTest::gtest_main lsre::project_flags)
  target_include_directories(train_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(train_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  gtest_discover_tests(train_tests PROPERTIES LABELS train DISCOVERY_TIMEOUT 60)
  add_test(NAME lsre.train.tiny_preset_learns
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-tiny-training.sh $<TARGET_FILE:lsre> train_tiny)
  set_tests_properties(lsre.train.tiny_preset_learns PROPERTIES LABELS "train;tools" TIMEOUT 900)
endif()
