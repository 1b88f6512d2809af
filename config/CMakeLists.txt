# config/: the shipped configuration files and lsre::config, the reader every
# config is read with (lsred.toml by the daemon, the [vlm] file by lsre label):
# a size limit, toml++'s errors by file, line and column, a strict table reader.
# Uses nothing of the project; daemon/ and tools/ both sit on it.
find_package(tomlplusplus 3 REQUIRED)

add_library(lsre_config src/toml_config_file.cpp src/toml_table_reader.cpp)
add_library(lsre::config ALIAS lsre_config)
target_include_directories(lsre_config PUBLIC include)
target_link_libraries(lsre_config PUBLIC tomlplusplus::tomlplusplus PRIVATE lsre::project_flags)
