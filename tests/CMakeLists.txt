# tests/: GoogleTest suites run by ctest, and the benchmarks (not run by ctest).
include(GoogleTest)

# Linked as objects, not as a static archive: the interposed malloc must be in
# every test binary whether or not the linker thinks it is needed.
add_library(lsre_allocation_counter OBJECT support/allocation_counter.cpp)
target_include_directories(lsre_allocation_counter PUBLIC support)
target_link_libraries(lsre_allocation_counter PRIVATE lsre::project_flags)

# A model whose margins are known by hand (for the Monitor's and lsred's numbers).
add_library(lsre_known_value_model STATIC support/known_value_model.cpp)
target_include_directories(lsre_known_value_model PUBLIC support)
target_link_libraries(lsre_known_value_model PUBLIC lsre::models PRIVATE lsre::project_flags)

add_executable(rt_tests
  rt/allocation_counter_test.cpp
  rt/fixed_arena_test.cpp
  rt/latency_histogram_test.cpp
  rt/overwriting_ring_test.cpp
  rt/periodic_task_test.cpp
  rt/process_setup_test.cpp
  rt/seqlock_test.cpp
  rt/spsc_ring_test.cpp
  rt/triple_buffer_test.cpp
  rt/watchdog_test.cpp)
target_link_libraries(rt_tests PRIVATE lsre::rt lsre_allocation_counter GTest::gtest_main lsre::project_flags)
gtest_discover_tests(rt_tests PROPERTIES LABELS rt DISCOVERY_TIMEOUT 60)

# The recorder's lock-free frame history (hal/): a hand-over structure like
# rt's, so it runs with them under ThreadSanitizer too (label rt).
add_executable(frame_history_tests hal/frame_history_test.cpp)
target_link_libraries(frame_history_tests PRIVATE lsre::hal_camera lsre_allocation_counter GTest::gtest_main
  lsre::project_flags)
gtest_discover_tests(frame_history_tests PROPERTIES LABELS "rt;hal" DISCOVERY_TIMEOUT 60)

add_executable(hal_tests hal/camera_source_test.cpp hal/camera_test.cpp hal/can_bus_test.cpp hal/candump_log_test.cpp
  hal/candump_replay_test.cpp hal/dbc_test.cpp hal/ego_state_test.cpp hal/physical_unit_test.cpp)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs videoio)
target_link_libraries(hal_tests PRIVATE lsre::hal lsre_allocation_counter opencv_core opencv_imgcodecs opencv_videoio GTest::gtest_main
  lsre::project_flags)
target_include_directories(hal_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(hal_tests PRIVATE LSRE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/hal"
  LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(hal_tests PROPERTIES LABELS hal DISCOVERY_TIMEOUT 60)

# SocketCAN for real, inside a qemu VM (this machine's kernel has no CAN).
# Emulated CPUs lack AVX-512, so the program is built from the same sources
# for baseline x86-64 rather than -march=native.
function(lsre_sources_of target result)
  get_target_property(directory ${target} SOURCE_DIR)
  get_target_property(files ${target} SOURCES)
  list(TRANSFORM files PREPEND "${directory}/")
  set(${result} ${files} PARENT_SCOPE)
endfunction()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
lsre_sources_of(lsre_rt rt_sources)
lsre_sources_of(lsre_hal_can hal_can_sources)
# It also holds the daemon's CAN output (its frame code, not lsred: OpenCV and
# Cyclone DDS would not fit the initramfs).
add_executable(hal_socketcan_tests hal/socketcan_test.cpp daemon/can_output_vm_test.cpp tools/can_monitor_vm_test.cpp
  ${PROJECT_SOURCE_DIR}/daemon/interface/src/risk_frame.cpp ${PROJECT_SOURCE_DIR}/daemon/interface/src/risk_frame_receiver.cpp
  ${PROJECT_SOURCE_DIR}/tools/lsre/can_monitor.cpp ${rt_sources} ${hal_can_sources})
target_include_directories(hal_socketcan_tests PRIVATE
  $<TARGET_PROPERTY:lsre_rt,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:lsre_hal_can,INTERFACE_INCLUDE_DIRECTORIES>
  ${PROJECT_SOURCE_DIR}/daemon/interface/include ${PROJECT_SOURCE_DIR}/models/include)
target_include_directories(hal_socketcan_tests SYSTEM PRIVATE $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(hal_socketcan_tests PRIVATE -march=x86-64 -mtune=generic)
target_compile_definitions(hal_socketcan_tests PRIVATE LSRE_CONFIG_DIR="/config")
target_include_directories(hal_socketcan_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/hal ${PROJECT_SOURCE_DIR}/tools/lsre)
target_link_libraries(hal_socketcan_tests PRIVATE Threads::Threads GTest::gtest_main lsre::project_flags)
set(LSRE_CAN_VM_DIR "/var/cache/lsre/can-vm" CACHE PATH
  "Kernel and CAN modules for the SocketCAN VM test (tests/hal/vm/prepare-kernel.sh fills it)")
add_test(NAME hal.socketcan_in_vm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hal/vm/run-in-can-vm.sh --kernel-dir ${LSRE_CAN_VM_DIR}
    --tool cansend --tool candump --copy ${PROJECT_SOURCE_DIR}/config/ego.dbc:/config/ego.dbc
    -- $<TARGET_FILE:hal_socketcan_tests>)
set_tests_properties(hal.socketcan_in_vm PROPERTIES LABELS "hal;vm" SKIP_RETURN_CODE 77 TIMEOUT 600)

find_package(nlohmann_json 3 REQUIRED)
add_executable(models_tests
  models/channel_last_conv_test.cpp
  models/golden_parity_test.cpp
  models/model_file_test.cpp
  models/monitor_test.cpp
  models/sha256_test.cpp
  models/view_resizer_test.cpp)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc)
target_link_libraries(models_tests PRIVATE opencv_core opencv_imgproc)
target_include_directories(models_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(models_tests PRIVATE LSRE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models/golden")
# The conv kernel is internal to the engine: its test reads models/src directly.
target_include_directories(models_tests PRIVATE ${PROJECT_SOURCE_DIR}/models/src)
target_link_libraries(models_tests PRIVATE lsre::models lsre_allocation_counter lsre_known_value_model nlohmann_json::nlohmann_json
  GTest::gtest_main lsre::project_flags)
gtest_discover_tests(models_tests PROPERTIES LABELS models DISCOVERY_TIMEOUT 60)

if(LSRE_WITH_TORCH)
  add_executable(models_parity_tests models/cpu_engine_parity_test.cpp)
  target_link_libraries(models_parity_tests PRIVATE lsre::torch_models GTest::gtest_main lsre::project_flags)
  gtest_discover_tests(models_parity_tests PROPERTIES LABELS "models;parity" DISCOVERY_TIMEOUT 120)

  # Rewrites the golden parity files from libtorch: `cmake --build build --target golden`.
  add_executable(models_make_golden models/make_golden.cpp)
  target_link_libraries(models_make_golden PRIVATE lsre::torch_models lsre::project_flags)
  add_custom_target(golden
    COMMAND models_make_golden ${CMAKE_CURRENT_SOURCE_DIR}/models/golden
    DEPENDS models_make_golden
    COMMENT "Writing tests/models/golden/ from libtorch")
else()
  message(STATUS "LSRE_WITH_TORCH is OFF: the libtorch parity tests are not built; "
                 "the golden parity tests check the CPU engine against committed libtorch outputs instead")
endif()

add_subdirectory(bench)
add_subdirectory(ros2)

# The `lsre` command, run as a user would run it. A test that checks output
# runs through expect_output.sh, which checks the exit status too (ctest's
# PASS_REGULAR_EXPRESSION would ignore it).
set(EXPECT_OUTPUT ${CMAKE_CURRENT_SOURCE_DIR}/support/expect_output.sh)
# Every tick runs; how many overran depends on the machine's load, which the
# benchmark reports and no test asserts.
# lsre inspect FILE.dbc lists what it read (extended multiplexing, a float
# signal) and the file's warnings; a DBC it cannot read exits 1, naming the place.
add_test(NAME lsre.inspect.dbc_lists_messages_signals_and_warnings
  COMMAND ${EXPECT_OUTPUT} 0 "Inner +8.8 +@1 unsigned .* multiplexed multiplexor by Outer 1-1 5-7"
          $<TARGET_FILE:lsre> inspect ${CMAKE_CURRENT_SOURCE_DIR}/hal/dbc/cantools_constructs.dbc)
set_tests_properties(lsre.inspect.dbc_lists_messages_signals_and_warnings PROPERTIES LABELS tools)
add_test(NAME lsre.inspect.dbc_warns_where_the_file_is_odd
  COMMAND ${EXPECT_OUTPUT} 0 "warning: .*cantools_constructs.dbc:35:6: VAL_ for unknown signal 'NoSuchSignal'"
          $<TARGET_FILE:lsre> inspect ${CMAKE_CURRENT_SOURCE_DIR}/hal/dbc/cantools_constructs.dbc)
set_tests_properties(lsre.inspect.dbc_warns_where_the_file_is_odd PROPERTIES LABELS tools)
add_test(NAME lsre.inspect.dbc_refuses_a_broken_file_by_place
  COMMAND ${EXPECT_OUTPUT} 1 "float_of_16_bits.dbc:3:14: signal 'A' is 16 bits, but SIG_VALTYPE_ 1"
          $<TARGET_FILE:lsre> inspect ${CMAKE_CURRENT_SOURCE_DIR}/hal/dbc/float_of_16_bits.dbc)
set_tests_properties(lsre.inspect.dbc_refuses_a_broken_file_by_place PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.runs_every_tick
  COMMAND ${EXPECT_OUTPUT} 0 "ticks 30, overruns [0-9]+, deadline misses [0-9]+"
          $<TARGET_FILE:lsre> bench scheduler --period-ms 10 --seconds 0.3 --work-ms 0)
set_tests_properties(lsre.bench_scheduler.runs_every_tick PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.exits_1_on_a_missed_deadline
  COMMAND sh -c "$<TARGET_FILE:lsre> bench scheduler --period-ms 10 --seconds 0.2 --work-ms 15 --fail-on-miss; test $? -eq 1")
set_tests_properties(lsre.bench_scheduler.exits_1_on_a_missed_deadline PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.refuses_a_budget_above_the_period
  COMMAND ${EXPECT_OUTPUT} 2 "--budget-ms: must not exceed --period-ms"
          $<TARGET_FILE:lsre> bench scheduler --period-ms 10 --budget-ms 20)
set_tests_properties(lsre.bench_scheduler.refuses_a_budget_above_the_period PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.refuses_a_negative_period
  COMMAND ${EXPECT_OUTPUT} 2 "--period-ms: Value -1 not in range"
          $<TARGET_FILE:lsre> bench scheduler --period-ms -1)
set_tests_properties(lsre.bench_scheduler.refuses_a_negative_period PROPERTIES LABELS tools)
# Each stage's row with its median and p99, and the whole step's.
add_test(NAME lsre.bench_model.prints_the_stage_table
  COMMAND ${EXPECT_OUTPUT} 0 "20 ticks.*\\| lsre cpu \\| encode +\\| +[0-9]+[.][0-9]+ \\| +[0-9]+[.][0-9]+ \\|.*\\| lsre cpu \\| filter +\\| +[0-9.]+ .*\\| lsre cpu \\| rollout +\\| +[0-9.]+ .*\\| lsre cpu \\| whole step +\\| +[0-9]+[.][0-9]+ \\| +[0-9]+[.][0-9]+ \\|"
          $<TARGET_FILE:lsre> bench model --ticks 20 --plans 1 --no-torch)
set_tests_properties(lsre.bench_model.prints_the_stage_table PROPERTIES LABELS tools)

add_executable(daemon_tests daemon/daemon_config_test.cpp daemon/monitor_tick_test.cpp
  daemon/recording_spool_test.cpp daemon/recording_triggers_test.cpp daemon/risk_frame_test.cpp
  daemon/risk_frame_receiver_test.cpp)
target_link_libraries(daemon_tests PRIVATE lsre::daemon_core lsre_allocation_counter lsre_known_value_model GTest::gtest_main
  lsre::project_flags)
target_compile_definitions(daemon_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(daemon_tests PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(daemon_dds_tests daemon/dds_link_test.cpp)
target_link_libraries(daemon_dds_tests PRIVATE lsre::daemon_dds GTest::gtest_main lsre::project_flags)
target_compile_definitions(daemon_dds_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(daemon_dds_tests PROPERTIES LABELS "daemon;dds" DISCOVERY_TIMEOUT 60)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)
add_library(lsre_daemon_test_clip STATIC daemon/test_clip.cpp)
target_include_directories(lsre_daemon_test_clip PUBLIC daemon)
target_include_directories(lsre_daemon_test_clip SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lsre_daemon_test_clip PUBLIC lsre::hal lsre::models GTest::gtest opencv_core opencv_imgcodecs
  opencv_imgproc PRIVATE lsre::project_flags)
target_compile_definitions(lsre_daemon_test_clip PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

add_executable(daemon_wiring_tests daemon/daemon_test.cpp daemon/recorder_test.cpp)
target_link_libraries(daemon_wiring_tests PRIVATE lsre::daemon lsre_daemon_test_clip lsre_allocation_counter lsre_known_value_model
  nlohmann_json::nlohmann_json GTest::gtest_main lsre::project_flags)
target_compile_definitions(daemon_wiring_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(daemon_wiring_tests PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

# lsred's lockstep replay against what lsre eval scores, on a simulated clip.
add_executable(daemon_eval_parity_tests daemon/lockstep_matches_eval_test.cpp)
target_link_libraries(daemon_eval_parity_tests PRIVATE lsre::daemon lsre::eval lsre::sim lsre_daemon_test_clip
  GTest::gtest_main lsre::project_flags)
target_compile_definitions(daemon_eval_parity_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
gtest_discover_tests(daemon_eval_parity_tests PROPERTIES LABELS "daemon;eval" DISCOVERY_TIMEOUT 60)

add_executable(lsred_process_tests daemon/lsred_process_test.cpp)
target_link_libraries(lsred_process_tests PRIVATE lsre::daemon_dds lsre_daemon_test_clip GTest::gtest_main
  lsre::project_flags)
target_compile_definitions(lsred_process_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_TEST_DBC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/hal/dbc" LSRE_LSRED="$<TARGET_FILE:lsred>" LSRE_LSRE="$<TARGET_FILE:lsre>")
add_dependencies(lsred_process_tests lsred lsre)
gtest_discover_tests(lsred_process_tests PROPERTIES LABELS "daemon;process" DISCOVERY_TIMEOUT 60)

# systemd/lsred.service as systemd reads it: verify, and an exposure of at most 3.0.
find_program(SYSTEMD_ANALYZE systemd-analyze)
if(SYSTEMD_ANALYZE)
  add_test(NAME systemd.lsred_service
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/systemd/check-unit.sh ${PROJECT_SOURCE_DIR}/systemd/lsred.service
      $<TARGET_FILE:lsred>)
  set_tests_properties(systemd.lsred_service PROPERTIES LABELS "daemon;systemd")
else()
  message(WARNING "systemd-analyze not found: the lsred.service checks are not run")
endif()

add_executable(sim_tests sim/sim_test.cpp)
target_link_libraries(sim_tests PRIVATE lsre::sim lsre::hal_can opencv_core opencv_imgcodecs GTest::gtest_main
  lsre::project_flags)
target_compile_definitions(sim_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(sim_tests PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

# The local HTTP server the VLM client is tested against.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(label_tests label/dataset_test.cpp label/label_test.cpp label/parallel_run_test.cpp label/vlm_client_test.cpp)
target_link_libraries(label_tests PRIVATE lsre::dataset lsre::label lsre::sim lsre::config PkgConfig::HTTPLIB
  opencv_core opencv_imgcodecs GTest::gtest_main lsre::project_flags)
target_include_directories(label_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(label_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(label_tests PROPERTIES LABELS label DISCOVERY_TIMEOUT 60)

if(LSRE_WITH_TORCH)
  add_executable(train_tests train/train_test.cpp)
  target_link_libraries(train_tests PRIVATE lsre::train lsre::label lsre::sim lsre::models opencv_core opencv_imgcodecs
    opencv_imgproc GTest::gtest_main lsre::project_flags)
  target_include_directories(train_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(train_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  gtest_discover_tests(train_tests PROPERTIES LABELS train DISCOVERY_TIMEOUT 60)
  add_test(NAME lsre.train.tiny_preset_learns
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/train/check-tiny-training.sh $<TARGET_FILE:lsre> train_tiny)
  set_tests_properties(lsre.train.tiny_preset_learns PROPERTIES LABELS "train;tools" TIMEOUT 900)
endif()

# The demo of `make run`: config/demo.toml is valid with the committed model
# (its SHA-256 included), and the reference model, replayed in lockstep on the
# demo clip, flags the school bus (onset 4.5 s, end 6.4 s) with its risk state
# or its early warning, and nothing in its first two seconds; its recorder
# (on in demo.toml) keeps the change to UNSAFE as a clip `lsre inspect` accepts.
add_test(NAME lsred.demo.reference_model_flags_the_school_bus
  COMMAND sh -c "rm -rf demo_check && $<TARGET_FILE:lsre> sim --scenario school_bus --seed 4 --out demo_check > /dev/null && $<TARGET_FILE:lsred> --check-config --config ${PROJECT_SOURCE_DIR}/config/demo.toml --replay demo_check/school_bus_indist_0000 --recordings demo_check/recordings && $<TARGET_FILE:lsred> --config ${PROJECT_SOURCE_DIR}/config/demo.toml --replay demo_check/school_bus_indist_0000 --lockstep --no-dds --recordings demo_check/recordings --output demo_check/reports.csv 2> /dev/null && awk -F, 'NR > 1 && $1 >= 45 && $1 <= 65 && ($2 == 2 || $3 == 1) { flagged++ } NR > 1 && $1 >= 1 && $1 <= 20 && ($2 == 2 || $3 == 1) { early++ } END { exit !(flagged >= 10 && early == 0) }' demo_check/reports.csv && ls demo_check/recordings | grep -q -- '-unsafe' && $<TARGET_FILE:lsre> inspect demo_check/recordings/*-unsafe* > /dev/null && rm -rf demo_check")
set_tests_properties(lsred.demo.reference_model_flags_the_school_bus PROPERTIES LABELS "daemon;tools")

# The CUDA engine: compiled in every CUDA build; its GPU tests SKIP with the reason without a GPU.
if(LSRE_WITH_CUDA)
  add_executable(cuda_tests cuda/cuda_engine_test.cpp)
  target_link_libraries(cuda_tests PRIVATE lsre::models_cuda lsre_allocation_counter GTest::gtest_main
    lsre::project_flags)
  gtest_discover_tests(cuda_tests PROPERTIES LABELS cuda DISCOVERY_TIMEOUT 60)
endif()

add_executable(eval_tests eval/eval_test.cpp eval/recording_score_test.cpp)
target_link_libraries(eval_tests PRIVATE lsre::eval lsre::sim lsre::hal_camera GTest::gtest_main lsre::project_flags)
target_compile_definitions(eval_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" LSRE_LSRE="$<TARGET_FILE:lsre>")
add_dependencies(eval_tests lsre)
gtest_discover_tests(eval_tests PROPERTIES LABELS eval DISCOVERY_TIMEOUT 60)
# `lsre eval --preset tiny` as a user runs it: the dataset made, every table, the plots, an empty split named.
add_test(NAME lsre.eval.tiny_preset_report_and_plots
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/eval/check-eval-tiny.sh $<TARGET_FILE:lsre> eval_tiny)
set_tests_properties(lsre.eval.tiny_preset_report_and_plots PROPERTIES LABELS "eval;tools" TIMEOUT 600)
# Shards as a cluster job runs them: sim dataset, label and eval in three concurrent processes, equal to one run.
add_test(NAME lsre.shards.equal_one_run
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/eval/check-shards.sh $<TARGET_FILE:lsre> shards_check)
set_tests_properties(lsre.shards.equal_one_run PROPERTIES LABELS "eval;label;sim;tools" TIMEOUT 600)

# `lsre label --config` against a scripted endpoint on 127.0.0.1: concurrency, cache, stop and resume.
add_executable(scripted_vlm_server label/scripted_vlm_server_main.cpp)
target_link_libraries(scripted_vlm_server PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json opencv_core
  opencv_imgcodecs CLI11::CLI11 lsre::project_flags)
target_include_directories(scripted_vlm_server SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_test(NAME lsre.label.vlm_endpoint_labels_caches_and_resumes
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/label/check-vlm-labelling.sh $<TARGET_FILE:lsre>
    $<TARGET_FILE:scripted_vlm_server> ${PROJECT_SOURCE_DIR}/config label_vlm_cli)
set_tests_properties(lsre.label.vlm_endpoint_labels_caches_and_resumes PROPERTIES LABELS "label;tools" TIMEOUT 120)

# lsred's recorder end to end: DDS and SIGUSR1 requests, lsre inspect, lsre label --config on the spool.
add_test(NAME lsred.recorder.requests_inspect_and_label
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/daemon/check-recording.sh $<TARGET_FILE:lsre> $<TARGET_FILE:lsred>
    $<TARGET_FILE:scripted_vlm_server> ${PROJECT_SOURCE_DIR}/config recording_check 230)
set_tests_properties(lsred.recorder.requests_inspect_and_label PROPERTIES LABELS "daemon;label;tools" TIMEOUT 180)

# `lsre label` as a user runs it: labels written into each clip, stride honoured, a broken labels.csv named.
add_test(NAME lsre.label.writes_teacher_labels_every_nth_frame
  COMMAND sh -c "rm -rf label_cli && $<TARGET_FILE:lsre> sim --scenario school_bus --clips 2 --duration 2 --size 16 --out label_cli > /dev/null && $<TARGET_FILE:lsre> label --dataset label_cli --every 5 > label_cli.txt && grep -q '| school_bus/indist | 40 | 8 |' label_cli.txt && grep -Eq '^5,0.500,[01],[01],0[.][0-9]+,1$' label_cli/school_bus_indist_0001/labels.csv && grep -Eq '^6,0.600,[01],[01],0[.][0-9]+,0$' label_cli/school_bus_indist_0001/labels.csv && test -f label_cli/teacher.json && sed -i '3s/.*/1,0.1,7,,,/' label_cli/school_bus_indist_0000/labels.csv && $<TARGET_FILE:lsre> label --dataset label_cli 2> label_cli.txt; test $? -eq 2 && grep -q 'labels.csv:3: gt_unsafe must be 0, 1 or empty' label_cli.txt && rm -rf label_cli label_cli.txt")
set_tests_properties(lsre.label.writes_teacher_labels_every_nth_frame PROPERTIES LABELS "label;tools")

# `lsre sim` as a user runs it (each checks the exit status and the files; no
# PASS_REGULAR_EXPRESSION, which would make ctest ignore the exit status).
add_test(NAME lsre.sim.writes_clips_their_preview_and_replaces_them_with_force
  COMMAND sh -c "rm -rf sim_cli && $<TARGET_FILE:lsre> sim --scenario school_bus --variant fewshot --clips 2 --duration 2 --out sim_cli/clips --preview sim_cli/preview.png --preview-frames 0,10 > sim_cli.txt && grep -q 'school_bus/fewshot | 40 |' sim_cli.txt && test -f sim_cli/preview.png && test -f sim_cli/clips/school_bus_fewshot_0001/meta.json && test -f sim_cli/clips/school_bus_fewshot_0001/cam/rear/000019.png && $<TARGET_FILE:lsre> sim --scenario school_bus --variant fewshot --clips 2 --duration 2 --out sim_cli/clips --force > /dev/null && test -z \"$(ls -A sim_cli/clips | grep partial)\" && rm -rf sim_cli sim_cli.txt")
set_tests_properties(lsre.sim.writes_clips_their_preview_and_replaces_them_with_force PROPERTIES LABELS "sim;tools")
add_test(NAME lsre.sim.refuses_an_unknown_scenario
  COMMAND sh -c "$<TARGET_FILE:lsre> sim --scenario ufo --out sim_refused 2> sim_refused.txt; test $? -eq 2 && grep -q 'scenario ufo: expected emergency_vehicle, construction_zone, school_bus or normal' sim_refused.txt")
set_tests_properties(lsre.sim.refuses_an_unknown_scenario PROPERTIES LABELS "sim;tools")
add_test(NAME lsre.sim.refuses_preview_frames_outside_the_clip_before_writing
  COMMAND sh -c "rm -rf sim_early && $<TARGET_FILE:lsre> sim --duration 2 --out sim_early --preview p.png --preview-frames 0,30 2> sim_early.txt; test $? -eq 2 && grep -q 'frame 30 is outside 0..19' sim_early.txt && test ! -e sim_early")
set_tests_properties(lsre.sim.refuses_preview_frames_outside_the_clip_before_writing PROPERTIES LABELS "sim;tools")
add_test(NAME lsre.sim.writes_views_for_a_vlm_at_384x216
  COMMAND sh -c "rm -rf sim_vlm && $<TARGET_FILE:lsre> sim --scenario construction_zone --duration 1 --size 384x216 --out sim_vlm > /dev/null && grep -q '\"width\": 384' sim_vlm/construction_zone_indist_0000/meta.json && test \"$(od -An -tu1 -j16 -N8 sim_vlm/construction_zone_indist_0000/cam/front/000000.png | tr -s ' ')\" = ' 0 0 1 128 0 0 0 216' && rm -rf sim_vlm")
set_tests_properties(lsre.sim.writes_views_for_a_vlm_at_384x216 PROPERTIES LABELS "sim;tools")
add_test(NAME lsre.sim.refuses_a_size_out_of_range
  COMMAND sh -c "$<TARGET_FILE:lsre> sim --size 8x8 --out sim_small 2> sim_small.txt; test $? -eq 2 && grep -q 'expected N or WxH, each 16..2048' sim_small.txt")
set_tests_properties(lsre.sim.refuses_a_size_out_of_range PROPERTIES LABELS "sim;tools")
add_test(NAME lsre.sim.refuses_a_folder_that_is_not_empty
  COMMAND sh -c "mkdir -p sim_full && touch sim_full/x && $<TARGET_FILE:lsre> sim --out sim_full; test $? -eq 2")
set_tests_properties(lsre.sim.refuses_a_folder_that_is_not_empty PROPERTIES LABELS "sim;tools")
add_test(NAME lsre.sim.dataset_tiny_has_its_splits
  COMMAND sh -c "rm -rf sim_tiny && $<TARGET_FILE:lsre> sim dataset --preset tiny --out sim_tiny --threads 1 && grep -q school_bus_fewshot_0003 sim_tiny/splits.json && rm -rf sim_tiny")
set_tests_properties(lsre.sim.dataset_tiny_has_its_splits PROPERTIES LABELS "sim;tools" TIMEOUT 300)

# `lsre inspect` on the committed golden model, and on a file that is not one.
# The checksum printed is the file's own, as sha256sum computes it.
add_test(NAME lsre.inspect.prints_metadata_tensors_and_checksum
  COMMAND sh -c "golden=${CMAKE_CURRENT_SOURCE_DIR}/models/golden/golden_model.safetensors && sum=$(sha256sum $golden | cut -d' ' -f1) && ${EXPECT_OUTPUT} 0 \"sha256 +$sum .*horizon.*rssm.gru.weight.*tensors, [0-9]+ parameters\" $<TARGET_FILE:lsre> inspect $golden")
set_tests_properties(lsre.inspect.prints_metadata_tensors_and_checksum PROPERTIES LABELS tools)
add_test(NAME lsre.inspect.refuses_a_file_that_is_not_a_model
  COMMAND ${EXPECT_OUTPUT} 1 "README.md: header length [0-9]+ does not fit the file"
          $<TARGET_FILE:lsre> inspect ${PROJECT_SOURCE_DIR}/README.md)
set_tests_properties(lsre.inspect.refuses_a_file_that_is_not_a_model PROPERTIES LABELS tools)

# lsre inspect on the text formats: a summary and exit 0, a broken file exit 1
# naming the line, a bad config exit 2 naming the key (tests/inspect/).
set(INSPECT_FILES ${CMAKE_CURRENT_SOURCE_DIR}/inspect)
add_test(NAME lsre.inspect.candump_log_lists_its_ids
  COMMAND ${EXPECT_OUTPUT} 0 "4 frames over 0.100 s .*1 extended.* id +100 +2 frames .* id +18DAF110 +1 frames"
          $<TARGET_FILE:lsre> inspect ${INSPECT_FILES}/ego.log)
add_test(NAME lsre.inspect.candump_log_with_garbage_is_broken
  COMMAND ${EXPECT_OUTPUT} 1 "sample.log:4: timestamp 'this' is not .*sample.log: 4 line\\(s\\) are not frames \\(8 are\\)"
          $<TARGET_FILE:lsre> inspect ${CMAKE_CURRENT_SOURCE_DIR}/hal/candump/sample.log)
add_test(NAME lsre.inspect.lsred_config_summary
  COMMAND ${EXPECT_OUTPUT} 0 "an lsred config .*camera +rear +/dev/video3, 640x480 .*6 ego signals"
          $<TARGET_FILE:lsre> inspect ${PROJECT_SOURCE_DIR}/config/lsred.toml)
add_test(NAME lsre.inspect.vlm_config_summary
  COMMAND ${EXPECT_OUTPUT} 0 "a VLM config for lsre label --config .*server +http://127.0.0.1:8000/v1"
          $<TARGET_FILE:lsre> inspect ${PROJECT_SOURCE_DIR}/config/vlm.toml)
add_test(NAME lsre.inspect.bad_config_exits_2_naming_the_key
  COMMAND ${EXPECT_OUTPUT} 2 "typo.toml:10:13: tick.budjet_ms: unknown key"
          $<TARGET_FILE:lsre> inspect ${INSPECT_FILES}/typo.toml)
add_test(NAME lsre.inspect.labels_whose_time_runs_back_are_broken
  COMMAND ${EXPECT_OUTPUT} 1 "labels.csv:4: t_s 0.100000 must be at least 1 ms after the frame before's \\(0.200000\\)"
          $<TARGET_FILE:lsre> inspect ${INSPECT_FILES}/labels.csv)
set_tests_properties(lsre.inspect.candump_log_lists_its_ids lsre.inspect.candump_log_with_garbage_is_broken
  lsre.inspect.lsred_config_summary lsre.inspect.vlm_config_summary lsre.inspect.bad_config_exits_2_naming_the_key
  lsre.inspect.labels_whose_time_runs_back_are_broken PROPERTIES LABELS tools)

# Each class of hostile file that fuzzing the readers found (tests/inspect/refused/,
# named by what is wrong): lsre inspect refuses it naming the file, the place where
# the format has one, and the problem; exit 1 for a broken file, 2 for a bad config.
set(REFUSED_FILES ${INSPECT_FILES}/refused)
function(lsre_inspect_refuses name file status pattern)
  add_test(NAME lsre.inspect.refuses.${name}
    COMMAND ${EXPECT_OUTPUT} ${status} "${pattern}" $<TARGET_FILE:lsre> inspect ${REFUSED_FILES}/${file})
  set_tests_properties(lsre.inspect.refuses.${name} PROPERTIES LABELS tools)
endfunction()
lsre_inspect_refuses(dbc_message_of_9_bytes message_of_9_bytes.dbc 1
  "message_of_9_bytes.dbc:9:15: message 'Wide': 9 bytes is not a CAN data length")
lsre_inspect_refuses(dbc_minimum_above_maximum minimum_above_maximum.dbc 1
  "minimum_above_maximum.dbc:10:6: signal 'Speed': its minimum 100 is above its maximum 0")
lsre_inspect_refuses(dbc_multiplexor_value_too_large multiplexor_value_too_large.dbc 1
  "multiplexor_value_too_large.dbc:11:12: multiplex value 'm99999999999999999999' is too large")
lsre_inspect_refuses(candump_timestamp_after_2262 timestamp_too_large.log 1
  "timestamp_too_large.log:1: timestamp '\\(9300000000.000000\\)' is after 2262")
lsre_inspect_refuses(candump_fd_frame_of_14_bytes fd_frame_of_14_bytes.log 1
  "fd_frame_of_14_bytes.log:1: CAN FD frame of 14 bytes")
lsre_inspect_refuses(candump_junk_after_a_frame junk_after_a_frame.log 1
  "junk_after_a_frame.log:1: unexpected text after the frame")
lsre_inspect_refuses(candump_only_garbage only_garbage.log 1
  "only_garbage.log:1: timestamp 'this' is not .*only_garbage.log: 2 line\\(s\\) are not frames \\(0 are\\)")
lsre_inspect_refuses(candump_error_frame_of_3_bytes error_frame_of_3_bytes.log 1
  "error_frame_of_3_bytes.log:1: error frame of 3 bytes \\(error frames carry 8\\)")
lsre_inspect_refuses(toml_nul_in_a_string nul_in_a_string.toml 2
  "nul_in_a_string.toml:2:20: .*unescaped control characters")
lsre_inspect_refuses(toml_non_ascii_where_whitespace_belongs toml_whitespace_u00a1.toml 2
  "toml_whitespace_u00a1.toml:2:5: a character outside ASCII outside a string or comment")
lsre_inspect_refuses(vlm_base_url_with_a_space base_url_with_a_space.toml 2
  "base_url_with_a_space.toml:8:12: vlm.base_url: a URL has no spaces or control characters")
lsre_inspect_refuses(vlm_base_url_without_host base_url_without_host.toml 2
  "base_url_without_host.toml:8:12: vlm.base_url: the URL has no host")
lsre_inspect_refuses(safetensors_nul_in_header nul_in_header.safetensors 1
  "nul_in_header.safetensors: header holds a NUL byte at offset 39")
lsre_inspect_refuses(meta_json_nested_too_deep deep_nesting/meta.json 1
  "deep_nesting/meta.json: nested deeper than 32 levels")
lsre_inspect_refuses(meta_json_number_overflow number_overflow/meta.json 1
  "number_overflow/meta.json: not JSON .*number overflow parsing '1e999'")
lsre_inspect_refuses(meta_json_frame_count_that_wraps frame_count_wraps/meta.json 1
  "frame_count_wraps/meta.json: key \"frames\" is out of range \\(9223372036854775808\\)")
lsre_inspect_refuses(meta_json_seed_that_wraps seed_wraps/meta.json 1
  "seed_wraps/meta.json: key \"seed\" is out of range \\(-1\\)")
lsre_inspect_refuses(meta_json_camera_name_a_path camera_name_a_path/meta.json 1
  "camera_name_a_path/meta.json: cameras\\[1\\].name \"../etc\" is not a folder name")
lsre_inspect_refuses(meta_json_camera_name_repeated camera_name_repeated/meta.json 1
  "camera_name_repeated/meta.json: cameras\\[1\\].name \"front\" is given twice")
lsre_inspect_refuses(splits_json_misspelt_key misspelt_key/splits.json 1
  "misspelt_key/splits.json: unknown key \"by_categroy\"")
lsre_inspect_refuses(splits_json_number_overflow clip_name_a_number/splits.json 1
  "clip_name_a_number/splits.json: not JSON .*number overflow")
lsre_inspect_refuses(splits_json_clip_in_no_split clip_in_no_split/splits.json 1
  "clip_in_no_split/splits.json: clip \"school_bus_indist_0000\" is in no split")
# A 2 GiB config (sparse: no disk) is refused by its size, before it is read.
add_test(NAME lsre.inspect.refuses.config_larger_than_1_mib
  COMMAND sh -c "truncate -s 2G huge.toml && ${EXPECT_OUTPUT} 2 'huge.toml: 2147483648 bytes; a config file is at most 1048576 bytes' $<TARGET_FILE:lsre> inspect huge.toml; status=$?; rm -f huge.toml; exit $status")
set_tests_properties(lsre.inspect.refuses.config_larger_than_1_mib PROPERTIES LABELS tools)
# lsre monitor --can names the interface and the call when it cannot listen.
add_test(NAME lsre.monitor.can_refuses_an_interface_it_cannot_open
  COMMAND ${EXPECT_OUTPUT} 1 "lsre monitor: no_such_can9: .*failed: "
          $<TARGET_FILE:lsre> monitor --can no_such_can9 --seconds 1)
set_tests_properties(lsre.monitor.can_refuses_an_interface_it_cannot_open PROPERTIES LABELS tools)

# The Debian package: cpack, lintian, its contents, lsred --check-config from
# the unpacked tree. It needs the Debian layout that `make configure` gives.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" AND CMAKE_INSTALL_SYSCONFDIR STREQUAL "/etc")
  add_test(NAME package.deb_passes_lintian_and_runs_unpacked
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/package/check-package.sh ${PROJECT_BINARY_DIR} package_check)
  set_tests_properties(package.deb_passes_lintian_and_runs_unpacked PROPERTIES LABELS "tools;package" TIMEOUT 300)
else()
  message(WARNING "the Debian package test needs -DCMAKE_INSTALL_PREFIX=/usr -DCMAKE_INSTALL_SYSCONFDIR=/etc "
    "(make configure passes them): not run in this build folder")
endif()

# The arrows of docs/architecture.md section 2 in the code: includes and links.
add_test(NAME architecture.includes_follow_the_arrows
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check-arrows.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(architecture.includes_follow_the_arrows PROPERTIES LABELS architecture)
