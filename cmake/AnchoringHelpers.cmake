# anchoring_add_library(name SRCS ... PUBLIC ... PRIVATE ...)
#   A module: target anchoring_<name>, alias anchoring::<name>, public headers
#   in include/ (so a module sees another's headers only by linking it).
function(anchoring_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;PUBLIC;PRIVATE" ${ARGN})
  add_library(anchoring_${name} ${ARG_SRCS})
  add_library(anchoring::${name} ALIAS anchoring_${name})
  target_include_directories(anchoring_${name}
    PUBLIC  ${CMAKE_CURRENT_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(anchoring_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  # -Wno-restrict: GCC 12 false positives inside libstdc++ string concatenation at -O3 (GCC PR 105329).
  target_compile_options(anchoring_${name} PRIVATE -Wall -Wextra -Wpedantic -Wno-restrict)
endfunction()

# anchoring_add_test(name SRCS ... DEPS ... LABEL unit|api|smoke|slow)
function(anchoring_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} anchoring::testing GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wno-restrict)  # -Wno-restrict: as for the libraries
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABEL}" DISCOVERY_TIMEOUT 30)
endfunction()
