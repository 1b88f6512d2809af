# tests/cuda/: the CUDA engine (CUDA builds only).
# The CUDA engine: compiled in every CUDA build; its GPU tests SKIP with the reason without a GPU.
if(LSRE_WITH_CUDA)
  add_executable(cuda_tests cuda_engine_test.cpp)
  target_link_libraries(cuda_tests PRIVATE lsre::models_cuda lsre_allocation_counter GTest::gtest_main
    lsre::project_flags)
  gtest_discover_tests(cuda_tests PROPERTIES LABELS cuda DISCOVERY_TIMEOUT 60)
endif()
