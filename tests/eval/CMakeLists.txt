# tests/eval/: the evaluation, `lsre eval` on the tiny preset, shards equal to one run.
add_executable(eval_tests eval_test.cpp recording_score_test.cpp)
target_link_libraries(eval_tests PRIVATE lsre::eval lsre::sim lsre::hal_camera GTest::gtest_main lsre::project_flags)
target_compile_definitions(eval_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" LSRE_LSRE="$<TARGET_FILE:lsre>")
add_dependencies(eval_tests lsre)
gtest_discover_tests(eval_tests PROPERTIES LABELS eval DISCOVERY_TIMEOUT 60)
# `lsre eval --preset tiny` as a user runs it: the dataset made, every table, the plots, an empty split named.
add_test(NAME lsre.eval.tiny_preset_report_and_plots
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-eval-tiny.sh $<TARGET_FILE:lsre> eval_tiny)
set_tests_properties(lsre.eval.tiny_preset_report_and_plots PROPERTIES LABELS "eval;tools" TIMEOUT 600)
# Shards as a cluster job runs them: sim dataset, label and eval in three concurrent processes, equal to one run.
add_test(NAME lsre.shards.equal_one_run
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-shards.sh $<TARGET_FILE:lsre> shards_check)
set_tests_properties(lsre.shards.equal_one_run PROPERTIES LABELS "eval;label;sim;tools" TIMEOUT 600)
