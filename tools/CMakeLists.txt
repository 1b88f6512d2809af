add_subdirectory(sim)
add_subdirectory(dataset)
add_subdirectory(label)
add_subdirectory(eval)
if(LSRE_WITH_TORCH)
  add_subdirectory(train)
endif()
find_package(nlohmann_json 3 REQUIRED)

# tools/: the `lsre` command (docs/architecture.md section 2). Each subcommand has its own
# file; main.cpp only parses the command line and dispatches.
add_executable(lsre
  lsre/main.cpp
  lsre/bench_model.cpp
  lsre/bench_scheduler.cpp
  lsre/blas_tuning.cpp
  lsre/can_monitor.cpp
  lsre/eval_command.cpp
  lsre/inspect_command.cpp
  lsre/inspect_files.cpp
  lsre/label_command.cpp
  lsre/vlm_labelling.cpp
  lsre/monitor.cpp
  lsre/default_paths.cpp
  lsre/progress_line.cpp
  lsre/sim_command.cpp)
target_include_directories(lsre PRIVATE lsre)
# lsre monitor subscribes through the daemon's DDS link: only daemon/ code knows Cyclone DDS.
target_link_libraries(lsre PRIVATE lsre::rt lsre::config lsre::models lsre::risk_frame lsre::daemon_config lsre::daemon_dds lsre::sim lsre::dataset lsre::label lsre::eval nlohmann_json::nlohmann_json
  CLI11::CLI11 lsre::project_flags)
target_compile_definitions(lsre PRIVATE LSRE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
  LSRE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" LSRE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
if(LSRE_WITH_TORCH)
  target_compile_definitions(lsre PRIVATE LSRE_BENCH_WITH_TORCH=1 LSRE_WITH_TRAINING=1)
  target_sources(lsre PRIVATE lsre/train_command.cpp)
  target_link_libraries(lsre PRIVATE lsre::torch_models lsre::train)
  # The model file records the revision it was trained from, as it is at build time.
  set(lsre_revision_header ${CMAKE_CURRENT_BINARY_DIR}/generated/lsre/source_revision.hpp)
  add_custom_target(lsre_source_revision
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${lsre_revision_header}
      -P ${PROJECT_SOURCE_DIR}/cmake/write_source_revision.cmake
    BYPRODUCTS ${lsre_revision_header})
  add_dependencies(lsre lsre_source_revision)
  target_include_directories(lsre PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
endif()
if(LSRE_WITH_CUDA)
  target_link_libraries(lsre PRIVATE lsre::models_cuda)
  target_compile_definitions(lsre PRIVATE LSRE_BENCH_WITH_CUDA=1)
endif()
# Eigen inlined with AVX-512 trips GCC 12's bug 105593 (see models/CMakeLists.txt).
set_source_files_properties(lsre/bench_model.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-uninitialized")

# Installed with the files it uses by default (default_paths.hpp): the
# reference model (top level), the ego DBC and the plot script.
install(TARGETS lsre RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${PROJECT_SOURCE_DIR}/config/ego.dbc DESTINATION ${LSRE_INSTALL_DATADIR}/dbc)
install(PROGRAMS eval/plot_risk.py DESTINATION ${LSRE_INSTALL_DATADIR}/eval)
