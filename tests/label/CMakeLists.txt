# tests/label/: the dataset library, the teacher, the VLM client against a local server, `lsre label`.
# The local HTTP server the VLM client is tested against.
add_executable(label_tests dataset_test.cpp label_test.cpp parallel_run_test.cpp vlm_client_test.cpp)
target_link_libraries(label_tests PRIVATE lsre::dataset lsre::label lsre::sim lsre::config PkgConfig::HTTPLIB
  opencv_core opencv_imgcodecs GTest::gtest_main lsre::project_flags)
target_include_directories(label_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(label_tests PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
gtest_discover_tests(label_tests PROPERTIES LABELS label DISCOVERY_TIMEOUT 60)

# `lsre label --config` against a scripted endpoint on 127.0.0.1: concurrency, cache, stop and resume.
add_executable(scripted_vlm_server scripted_vlm_server_main.cpp)
target_link_libraries(scripted_vlm_server PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json opencv_core
  opencv_imgcodecs CLI11::CLI11 lsre::project_flags)
target_include_directories(scripted_vlm_server SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_test(NAME lsre.label.vlm_endpoint_labels_caches_and_resumes
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-vlm-labelling.sh $<TARGET_FILE:lsre>
    $<TARGET_FILE:scripted_vlm_server> ${PROJECT_SOURCE_DIR}/config label_vlm_cli)
set_tests_properties(lsre.label.vlm_endpoint_labels_caches_and_resumes PROPERTIES LABELS "label;tools" TIMEOUT 120)

# `lsre label` as a user runs it: labels written into each clip, stride honoured, a broken labels.csv named.
add_test(NAME lsre.label.writes_teacher_labels_every_nth_frame
  COMMAND sh -c "rm -rf label_cli && $<TARGET_FILE:lsre> sim --scenario school_bus --clips 2 --duration 2 --size 16 --out label_cli > /dev/null && $<TARGET_FILE:lsre> label --dataset label_cli --every 5 > label_cli.txt && grep -q '| school_bus/indist | 40 | 8 |' label_cli.txt && grep -Eq '^5,0.500,[01],[01],0[.][0-9]+,1$' label_cli/school_bus_indist_0001/labels.csv && grep -Eq '^6,0.600,[01],[01],0[.][0-9]+,0$' label_cli/school_bus_indist_0001/labels.csv && test -f label_cli/teacher.json && sed -i '3s/.*/1,0.1,7,,,/' label_cli/school_bus_indist_0000/labels.csv && $<TARGET_FILE:lsre> label --dataset label_cli 2> label_cli.txt; test $? -eq 2 && grep -q 'labels.csv:3: gt_unsafe must be 0, 1 or empty' label_cli.txt && rm -rf label_cli label_cli.txt")
set_tests_properties(lsre.label.writes_teacher_labels_every_nth_frame PROPERTIES LABELS "label;tools")
