# tests/models/: the model file, the CPU engine against libtorch's golden outputs, Monitor.
add_executable(models_tests
  channel_last_conv_test.cpp
  golden_parity_test.cpp
  model_file_test.cpp
  monitor_test.cpp
  sha256_test.cpp
  view_resizer_test.cpp)
target_link_libraries(models_tests PRIVATE opencv_core opencv_imgproc)
target_include_directories(models_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(models_tests PRIVATE LSRE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
# The conv kernel is internal to the engine: its test reads models/src directly.
target_include_directories(models_tests PRIVATE ${PROJECT_SOURCE_DIR}/models/src)
target_link_libraries(models_tests PRIVATE lsre::models lsre_allocation_counter lsre_known_value_model nlohmann_json::nlohmann_json
  GTest::gtest_main lsre::project_flags)
gtest_discover_tests(models_tests PROPERTIES LABELS models DISCOVERY_TIMEOUT 60)

if(LSRE_WITH_TORCH)
  add_executable(models_parity_tests cpu_engine_parity_test.cpp)
  target_link_libraries(models_parity_tests PRIVATE lsre::torch_models GTest::gtest_main lsre::project_flags)
  gtest_discover_tests(models_parity_tests PROPERTIES LABELS "models;parity" DISCOVERY_TIMEOUT 120)

  # Rewrites the golden parity files from libtorch: `cmake --build build --target golden`.
  add_executable(models_make_golden make_golden.cpp)
  target_link_libraries(models_make_golden PRIVATE lsre::torch_models lsre::project_flags)
  add_custom_target(golden
    COMMAND models_make_golden ${CMAKE_CURRENT_SOURCE_DIR}/golden
    DEPENDS models_make_golden
    COMMENT "Writing tests/models/golden/ from libtorch")
else()
  message(STATUS "LSRE_WITH_TORCH is OFF: the libtorch parity tests are not built; "
                 "the golden parity tests check the CPU engine against committed libtorch outputs instead")
endif()
