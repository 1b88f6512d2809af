# libFuzzer harnesses for the readers of what others write (DBC files, candump
# logs, lsred.toml and vlm.toml, model files, meta.json, labels.csv, splits.json,
# VLM answers, the CAN risk frame and its receiver).
# A project of its own, built with clang (libFuzzer, AddressSanitizer,
# UndefinedBehaviorSanitizer) from the product's own sources: `make fuzz`
# configures it in build-fuzz/ and runs each harness (tests/fuzz/README.md).
cmake_minimum_required(VERSION 3.25)
project(lsre_fuzz CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzzers need clang's libFuzzer: configure with CXX=clang++ (make fuzz does)")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
get_filename_component(LSRE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
add_compile_options(${sanitizers} -g -O1 -Wall -Wextra -Werror)
add_link_options(${sanitizers})

# One harness: tests/fuzz/<name>_fuzzer.cpp with the product sources it reads through.
function(lsre_fuzzer name)
  list(TRANSFORM ARGN PREPEND ${LSRE_ROOT}/)
  add_executable(fuzz_${name} ${name}_fuzzer.cpp ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${LSRE_ROOT}/rt/include ${LSRE_ROOT}/hal/include
    ${LSRE_ROOT}/models/include ${LSRE_ROOT}/daemon/interface/include ${LSRE_ROOT}/config/include ${LSRE_ROOT}/tools/dataset/include
    ${LSRE_ROOT}/tools/label/include)
  target_link_libraries(fuzz_${name} PRIVATE nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus Eigen3::Eigen)
endfunction()

lsre_fuzzer(dbc hal/src/dbc_parser.cpp hal/src/dbc_codec.cpp)
lsre_fuzzer(candump hal/src/candump_log.cpp)
lsre_fuzzer(lsred_config daemon/interface/src/daemon_config.cpp config/src/toml_config_file.cpp
  config/src/toml_table_reader.cpp hal/src/ego_state.cpp hal/src/physical_unit.cpp hal/src/dbc_parser.cpp
  hal/src/dbc_codec.cpp models/src/model_metadata.cpp models/src/architecture.cpp)
lsre_fuzzer(safetensors models/src/safetensors.cpp)
lsre_fuzzer(labels_csv tools/dataset/src/labels_csv.cpp)
lsre_fuzzer(vlm_answer tools/label/src/vlm_answer.cpp)
lsre_fuzzer(vlm_config tools/label/src/vlm_config.cpp config/src/toml_config_file.cpp config/src/toml_table_reader.cpp)
lsre_fuzzer(meta_json tools/dataset/src/clip.cpp hal/src/ego_state.cpp hal/src/physical_unit.cpp
  hal/src/dbc_parser.cpp hal/src/dbc_codec.cpp hal/src/candump_log.cpp)
lsre_fuzzer(risk_frame daemon/interface/src/risk_frame.cpp)
lsre_fuzzer(risk_frame_receiver daemon/interface/src/risk_frame.cpp daemon/interface/src/risk_frame_receiver.cpp)
lsre_fuzzer(splits_json tools/dataset/src/splits.cpp)
lsre_fuzzer(load_model models/src/model_file.cpp models/src/safetensors.cpp models/src/model_metadata.cpp
  models/src/architecture.cpp)
