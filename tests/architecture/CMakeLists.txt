# tests/architecture/: the arrows of docs/architecture.md in the code.
# The arrows of docs/architecture.md section 2 in the code: includes and links.
add_test(NAME architecture.includes_follow_the_arrows
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check-arrows.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(architecture.includes_follow_the_arrows PROPERTIES LABELS architecture)
