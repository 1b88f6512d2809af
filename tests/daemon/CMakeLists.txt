# tests/daemon/: lsred's parts, its wiring in lockstep, lsred as a process, the demo and the recorder end to end.
add_executable(daemon_tests daemon_config_test.cpp monitor_tick_test.cpp
  recording_spool_test.cpp recording_triggers_test.cpp risk_frame_test.cpp
  risk_frame_receiver_test.cpp)
target_link_libraries(daemon_tests PRIVATE lsre::daemon_core lsre_allocation_counter lsre_known_value_model GTest::gtest_main
  lsre::project_flags)
target_compile_definitions(daemon_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(daemon_tests PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(daemon_dds_tests dds_link_test.cpp)
target_link_libraries(daemon_dds_tests PRIVATE lsre::daemon_dds GTest::gtest_main lsre::project_flags)
target_compile_definitions(daemon_dds_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(daemon_dds_tests PROPERTIES LABELS "daemon;dds" DISCOVERY_TIMEOUT 60)

add_library(lsre_daemon_test_clip STATIC test_clip.cpp)
target_include_directories(lsre_daemon_test_clip PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(lsre_daemon_test_clip SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lsre_daemon_test_clip PUBLIC lsre::hal lsre::models GTest::gtest opencv_core opencv_imgcodecs
  opencv_imgproc PRIVATE lsre::project_flags)
target_compile_definitions(lsre_daemon_test_clip PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

add_executable(daemon_wiring_tests daemon_test.cpp recorder_test.cpp)
target_link_libraries(daemon_wiring_tests PRIVATE lsre::daemon lsre_daemon_test_clip lsre_allocation_counter lsre_known_value_model
  nlohmann_json::nlohmann_json GTest::gtest_main lsre::project_flags)
target_compile_definitions(daemon_wiring_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(daemon_wiring_tests PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

# lsred's lockstep replay against what lsre eval scores, on a simulated clip.
add_executable(daemon_eval_parity_tests lockstep_matches_eval_test.cpp)
target_link_libraries(daemon_eval_parity_tests PRIVATE lsre::daemon lsre::eval lsre::sim lsre_daemon_test_clip
  GTest::gtest_main lsre::project_flags)
target_compile_definitions(daemon_eval_parity_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
gtest_discover_tests(daemon_eval_parity_tests PROPERTIES LABELS "daemon;eval" DISCOVERY_TIMEOUT 60)

add_executable(lsred_process_tests lsred_process_test.cpp)
target_link_libraries(lsred_process_tests PRIVATE lsre::daemon_dds lsre_daemon_test_clip GTest::gtest_main
  lsre::project_flags)
target_compile_definitions(lsred_process_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_TEST_DBC_DIR="${LSRE_TESTS_DIR}/hal/dbc" LSRE_LSRED="$<TARGET_FILE:lsred>" LSRE_LSRE="$<TARGET_FILE:lsre>")
add_dependencies(lsred_process_tests lsred lsre)
gtest_discover_tests(lsred_process_tests PROPERTIES LABELS "daemon;process" DISCOVERY_TIMEOUT 60)

# The demo of `make run`: config/demo.toml is valid with the committed model
# (its SHA-256 included), and the reference model, replayed in lockstep on the
# demo clip, flags the school bus (onset 4.5 s, end 6.4 s) with its risk state
# or its early warning, and nothing in its first two seconds; its recorder
# (on in demo.toml) keeps the change to UNSAFE as a clip `lsre inspect` accepts.
add_test(NAME lsred.demo.reference_model_flags_the_school_bus
  COMMAND sh -c "rm -rf demo_check && $<TARGET_FILE:lsre> sim --scenario school_bus --seed 4 --out demo_check > /dev/null && $<TARGET_FILE:lsred> --check-config --config ${PROJECT_SOURCE_DIR}/config/demo.toml --replay demo_check/school_bus_indist_0000 --recordings demo_check/recordings && $<TARGET_FILE:lsred> --config ${PROJECT_SOURCE_DIR}/config/demo.toml --replay demo_check/school_bus_indist_0000 --lockstep --no-dds --recordings demo_check/recordings --output demo_check/reports.csv 2> /dev/null && awk -F, 'NR > 1 && $1 >= 45 && $1 <= 65 && ($2 == 2 || $3 == 1) { flagged++ } NR > 1 && $1 >= 1 && $1 <= 20 && ($2 == 2 || $3 == 1) { early++ } END { exit !(flagged >= 10 && early == 0) }' demo_check/reports.csv && ls demo_check/recordings | grep -q -- '-unsafe' && $<TARGET_FILE:lsre> inspect demo_check/recordings/*-unsafe* > /dev/null && rm -rf demo_check")
set_tests_properties(lsred.demo.reference_model_flags_the_school_bus PROPERTIES LABELS "daemon;tools")

# lsred's recorder end to end: DDS and SIGUSR1 requests, lsre inspect, lsre label --config on the spool.
add_test(NAME lsred.recorder.requests_inspect_and_label
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-recording.sh $<TARGET_FILE:lsre> $<TARGET_FILE:lsred>
    $<TARGET_FILE:scripted_vlm_server> ${PROJECT_SOURCE_DIR}/config recording_check 230)
set_tests_properties(lsred.recorder.requests_inspect_and_label PROPERTIES LABELS "daemon;label;tools" TIMEOUT 180)
