# pv_add_library(NAME SOURCES ... [DEPS ...]): a static library of the product, includes from
# the source root ("pipeline/stereo/range.h").
function(pv_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# pv_add_test(NAME SOURCES ... [DEPS ...] [LABELS ...]): a GoogleTest binary whose tests CTest
# discovers one by one, labelled unit or by LABELS (one label). Label "slow" keeps a test out
# of the default run.
function(pv_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    PV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # One label: gtest_discover_tests flattens PROPERTIES, so a list would lose all but its
  # first element. LABELS (e.g. slow) replaces the default label unit.
  set(labels unit)
  if(ARG_LABELS)
    list(GET ARG_LABELS 0 labels)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
endfunction()
