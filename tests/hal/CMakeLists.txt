# tests/hal/: hal's suites, and SocketCAN for real inside the qemu VM.

# The recorder's lock-free frame history (hal/): a hand-over structure like
# rt's, so it runs with them under ThreadSanitizer too (label rt).
add_executable(frame_history_tests frame_history_test.cpp)
target_link_libraries(frame_history_tests PRIVATE lsre::hal_camera lsre_allocation_counter GTest::gtest_main
  lsre::project_flags)
gtest_discover_tests(frame_history_tests PROPERTIES LABELS "rt;hal" DISCOVERY_TIMEOUT 60)

add_executable(hal_tests camera_source_test.cpp camera_test.cpp can_bus_test.cpp candump_log_test.cpp
  candump_replay_test.cpp dbc_test.cpp ego_state_test.cpp physical_unit_test.cpp)
target_link_libraries(hal_tests PRIVATE lsre::hal lsre_allocation_counter opencv_core opencv_imgcodecs opencv_videoio GTest::gtest_main
  lsre::project_flags)
target_include_directories(hal_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(hal_tests PRIVATE LSRE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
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
lsre_sources_of(lsre_rt rt_sources)
lsre_sources_of(lsre_hal_can hal_can_sources)
# It also holds the daemon's CAN output (its frame code, not lsred: OpenCV and
# Cyclone DDS would not fit the initramfs).
add_executable(hal_socketcan_tests socketcan_test.cpp ${LSRE_TESTS_DIR}/daemon/can_output_vm_test.cpp ${LSRE_TESTS_DIR}/tools/can_monitor_vm_test.cpp
  ${PROJECT_SOURCE_DIR}/daemon/interface/src/risk_frame.cpp ${PROJECT_SOURCE_DIR}/daemon/interface/src/risk_frame_receiver.cpp
  ${PROJECT_SOURCE_DIR}/tools/lsre/can_monitor.cpp ${rt_sources} ${hal_can_sources})
target_include_directories(hal_socketcan_tests PRIVATE
  $<TARGET_PROPERTY:lsre_rt,INTERFACE_INCLUDE_DIRECTORIES>
  $<TARGET_PROPERTY:lsre_hal_can,INTERFACE_INCLUDE_DIRECTORIES>
  ${PROJECT_SOURCE_DIR}/daemon/interface/include ${PROJECT_SOURCE_DIR}/models/include)
target_include_directories(hal_socketcan_tests SYSTEM PRIVATE $<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(hal_socketcan_tests PRIVATE -march=x86-64 -mtune=generic)
target_compile_definitions(hal_socketcan_tests PRIVATE LSRE_CONFIG_DIR="/config")
target_include_directories(hal_socketcan_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tools/lsre)
target_link_libraries(hal_socketcan_tests PRIVATE Threads::Threads GTest::gtest_main lsre::project_flags)
set(LSRE_CAN_VM_DIR "/var/cache/lsre/can-vm" CACHE PATH
  "Kernel and CAN modules for the SocketCAN VM test (tests/hal/vm/prepare-kernel.sh fills it)")
add_test(NAME hal.socketcan_in_vm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm/run-in-can-vm.sh --kernel-dir ${LSRE_CAN_VM_DIR}
    --tool cansend --tool candump --copy ${PROJECT_SOURCE_DIR}/config/ego.dbc:/config/ego.dbc
    -- $<TARGET_FILE:hal_socketcan_tests>)
set_tests_properties(hal.socketcan_in_vm PROPERTIES LABELS "hal;vm" SKIP_RETURN_CODE 77 TIMEOUT 600)
