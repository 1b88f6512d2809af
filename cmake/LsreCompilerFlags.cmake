# Warnings and sanitizers for the project's own targets. Project targets link
# lsre::project_flags; third-party headers stay outside -Werror because they are
# included as SYSTEM by their imported targets.

set(LSRE_SANITIZE "" CACHE STRING "Build with a sanitizer: address, thread, undefined or empty")
set_property(CACHE LSRE_SANITIZE PROPERTY STRINGS "" address thread undefined)
if(NOT LSRE_SANITIZE MATCHES "^(|address|thread|undefined)$")
  message(FATAL_ERROR "LSRE_SANITIZE=${LSRE_SANITIZE}: expected address, thread, undefined or empty")
endif()

# The engines are compiled for the machine that builds them (the build and CI
# machines run what they build); a vehicle build names its target CPU, for
# example -DLSRE_ARCH=armv8.2-a. Applied to every target so that all code
# sharing Eigen's inline functions is compiled alike.
set(LSRE_ARCH "native" CACHE STRING "Target CPU for -march (empty: the compiler's default)")
if(LSRE_ARCH)
  add_compile_options(-march=${LSRE_ARCH})
endif()

add_library(lsre_project_flags INTERFACE)
add_library(lsre::project_flags ALIAS lsre_project_flags)
target_compile_options(lsre_project_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Werror $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor -Wold-style-cast>)

if(LSRE_SANITIZE)
  set(sanitizer_flags -fsanitize=${LSRE_SANITIZE} -fno-omit-frame-pointer)
  if(LSRE_SANITIZE STREQUAL "undefined")
    list(APPEND sanitizer_flags -fno-sanitize-recover=undefined)
  endif()
  if(LSRE_SANITIZE STREQUAL "thread")
    # GCC warns that TSan does not model std::atomic_thread_fence. The fences
    # are still emitted; rt/ keeps every shared access atomic (seqlock payloads
    # included), so TSan sees all the synchronisation it needs without them.
    list(APPEND sanitizer_flags -Wno-tsan)
  endif()
  # Applied to every target, not only the project's, so that instrumented and
  # uninstrumented code never share an object (TSan reports false races then).
  add_compile_options(${sanitizer_flags})
  add_link_options(${sanitizer_flags})
endif()
