# docs/man/: the manual pages of lsred (8) and lsre (1), installed gzipped
# (-n: no name or time stamp, so the package builds the same bytes twice).
find_program(LSRE_GZIP gzip REQUIRED)
set(pages lsred.8 lsre.1)
set(compressed)
foreach(page IN LISTS pages)
  set(output ${CMAKE_CURRENT_BINARY_DIR}/${page}.gz)
  add_custom_command(OUTPUT ${output}
    COMMAND ${LSRE_GZIP} -9 -n -c ${CMAKE_CURRENT_SOURCE_DIR}/${page} > ${output}
    DEPENDS ${page})
  list(APPEND compressed ${output})
  string(REGEX MATCH "[0-9]$" section ${page})
  install(FILES ${output} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endforeach()
add_custom_target(lsre_man_pages ALL DEPENDS ${compressed})
