# lsre: on-vehicle semantic-risk monitor. Top-level build; README.md's Layout
# table says what each folder holds.
cmake_minimum_required(VERSION 3.25)
project(lsre VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(LsreCompilerFlags)
include(LsreOptionalDependencies)
include(GNUInstallDirs)
include(LsreInstallLayout)

find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
find_package(Boost QUIET)
find_package(CLI11 QUIET)
if(NOT CLI11_FOUND)
  message(FATAL_ERROR "CLI11 not found: run tools/install-dependencies.sh (Debian package libcli11-dev)")
endif()

enable_testing()

add_subdirectory(rt)
add_subdirectory(config)
add_subdirectory(hal)
add_subdirectory(models)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(tests)

lsre_print_summary()
add_subdirectory(systemd)

# The configuration lsred.service points at, and the files it names: lsred.toml
# with the installed reference model and DBC.
lsre_write_with_install_paths(config/lsred.toml ${CMAKE_CURRENT_BINARY_DIR}/installed/lsred.toml)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/installed/lsred.toml config/ego.dbc config/lsre_output.dbc
  config/cyclonedds.xml DESTINATION ${LSRE_INSTALL_CONFDIR})
install(FILES models/lsre-v1.safetensors models/lsre-v1.safetensors.report.json
  DESTINATION ${LSRE_INSTALL_DATADIR}/models)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
add_subdirectory(docs/man)
include(LsrePackage)
