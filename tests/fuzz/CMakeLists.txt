# libFuzzer targets (MVNAV_FUZZ=ON, clang only); how to run them: tests/fuzz/README.md.

# mvnav_add_fuzzer(name LIBS ...): mvnav_fuzz_<name> from fuzz_<name>.cpp, with libFuzzer's main.
function(mvnav_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  set(target mvnav_fuzz_${name})
  add_executable(${target} fuzz_${name}.cpp)
  target_link_libraries(${target} PRIVATE ${ARG_LIBS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  mvnav_enable_warnings(${target})
  list(APPEND MVNAV_FUZZERS ${target})
  set(MVNAV_FUZZERS ${MVNAV_FUZZERS} PARENT_SCOPE)
endfunction()

set(MVNAV_FUZZERS)
mvnav_add_fuzzer(mv_log LIBS mvnav::core)
if(TARGET mvnav_tool_common)
  mvnav_add_fuzzer(setup_toml LIBS mvnav_tool_common)
endif()
if(TARGET mvnav_pioneer)
  mvnav_add_fuzzer(pioneer LIBS mvnav::pioneer)
  # The fake serial port of the driver tests.
  target_include_directories(mvnav_fuzz_pioneer PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endif()
if(MVNAV_WITH_FFMPEG)
  mvnav_add_fuzzer(mv_source LIBS mvnav::av)
endif()
add_custom_target(mvnav_fuzzers DEPENDS ${MVNAV_FUZZERS})
