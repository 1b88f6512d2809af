# tests/: GoogleTest suites run by ctest, one folder per part with its own
# CMakeLists.txt, and the benchmarks (not run by ctest). Every test program is
# written to build/tests/ (scripts such as tests/mutation-check.sh find them there).
include(GoogleTest)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set(LSRE_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR})

find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc videoio)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# The `lsre` command, run as a user would run it. A test that checks output
# runs through expect_output.sh, which checks the exit status too (ctest's
# PASS_REGULAR_EXPRESSION would ignore it).
set(EXPECT_OUTPUT ${CMAKE_CURRENT_SOURCE_DIR}/support/expect_output.sh)

# Linked as objects, not as a static archive: the interposed malloc must be in
# every test binary whether or not the linker thinks it is needed.
add_library(lsre_allocation_counter OBJECT support/allocation_counter.cpp)
target_include_directories(lsre_allocation_counter PUBLIC support)
target_link_libraries(lsre_allocation_counter PRIVATE lsre::project_flags)

# A model whose margins are known by hand (for the Monitor's and lsred's numbers).
add_library(lsre_known_value_model STATIC support/known_value_model.cpp)
target_include_directories(lsre_known_value_model PUBLIC support)
target_link_libraries(lsre_known_value_model PUBLIC lsre::models PRIVATE lsre::project_flags)

foreach(part rt hal models daemon systemd sim label train cuda eval tools package architecture)
  add_subdirectory(${part})
endforeach()
add_subdirectory(bench)
add_subdirectory(ros2)
