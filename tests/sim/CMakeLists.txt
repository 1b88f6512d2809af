# tests/sim/: the simulator, and `lsre sim` as a user runs it.
add_executable(sim_tests sim_test.cpp)
target_link_libraries(sim_tests PRIVATE lsre::sim lsre::hal_can opencv_core opencv_imgcodecs GTest::gtest_main
  lsre::project_flags)
target_compile_definitions(sim_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(sim_tests PROPERTIES LABELS sim DISCOVERY_TIMEOUT 60)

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
