# Fuzz targets of the protocol codecs (robot line codec, Modbus request check and PLC map).
#
# Default build (any compiler): each target is linked with replay_main.cpp and run by CTest
# over its corpus, so every corpus file is a regression test.
# PV_BUILD_FUZZ=ON: the same targets are also built as libFuzzer binaries with clang
# (-fsanitize=fuzzer,address,undefined), independently of the project's compiler:
#   ninja -C build fuzz_robot_line && build/tests/fuzz/libfuzzer/fuzz_robot_line tests/fuzz/corpus/robot_line
set(PV_FUZZ_CODEC_SOURCES
  ${PROJECT_SOURCE_DIR}/common/error.cpp
  ${PROJECT_SOURCE_DIR}/daemon/servers/protocol_codes.cpp
  ${PROJECT_SOURCE_DIR}/daemon/servers/robot_codec.cpp
  ${PROJECT_SOURCE_DIR}/daemon/servers/robot_session.cpp
  ${PROJECT_SOURCE_DIR}/daemon/servers/plc_map.cpp)

foreach(target fuzz_robot_line fuzz_modbus_request)
  string(REPLACE "fuzz_" "" corpus ${target})
  add_executable(${target}_replay ${target}.cpp replay_main.cpp)
  target_link_libraries(${target}_replay PRIVATE pv_servers)
  target_include_directories(${target}_replay PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME ${target}_corpus
           COMMAND ${target}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus})
  set_tests_properties(${target}_corpus PROPERTIES LABELS "unit;fuzz" TIMEOUT 60)

  if(PV_BUILD_FUZZ)
    find_program(PV_CLANGXX NAMES clang++ clang++-14 REQUIRED)
    add_custom_command(
      OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer/${target}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer
      COMMAND ${PV_CLANGXX} -std=c++2b -O1 -g -fsanitize=fuzzer,address,undefined
              -fno-sanitize-recover=undefined
              -isystem ${CMAKE_CURRENT_SOURCE_DIR}/compat
              -I${PROJECT_SOURCE_DIR} -I${CMAKE_CURRENT_SOURCE_DIR}
              ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp ${PV_FUZZ_CODEC_SOURCES}
              -o ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer/${target}
      DEPENDS ${target}.cpp fuzz_cell.h compat/expected ${PV_FUZZ_CODEC_SOURCES}
      COMMENT "libFuzzer target ${target} (clang)"
      VERBATIM)
    add_custom_target(${target} ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer/${target})
  endif()
endforeach()
