# libFuzzer targets (docs/reliability.md). Included only with -DSTANDCAL_FUZZ=ON and clang;
# the top-level CMakeLists adds -fsanitize=fuzzer-no-link,address,undefined to
# every library so the parsers' coverage guides the fuzzer. See docs/reliability.md
# and scripts/fuzz.sh.
#
# The targets link the libraries they fuzz (standcal::checks, standcal::control, …).

set(STANDCAL_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
    -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage-ignorelist.txt
    -fno-sanitize-recover=undefined)
function(standcal_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE ${STANDCAL_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${STANDCAL_FUZZ_FLAGS})
  target_link_libraries(${name} PRIVATE ${ARGN})
endfunction()

standcal_fuzz_target(fuzz_block_frame standcal::drivers)
standcal_fuzz_target(fuzz_register_decode standcal::drivers)
standcal_fuzz_target(fuzz_config standcal::drivers standcal::estimator standcal::checks)
standcal_fuzz_target(fuzz_control_request standcal::control)
standcal_fuzz_target(fuzz_calibration standcal::calibration)
standcal_fuzz_target(fuzz_device_description standcal::drivers)
standcal_fuzz_target(fuzz_command_reply standcal::drivers)
standcal_fuzz_target(fuzz_stream_parser standcal::drivers)
# The last two read the shipped descriptions (config/devices/) at start.
foreach(t fuzz_command_reply fuzz_stream_parser)
  target_compile_definitions(${t} PRIVATE STANDCAL_DEVICES_DIR="${CMAKE_SOURCE_DIR}/config/devices")
endforeach()

# Bounded runs as ctest tests (label "fuzz"). New inputs go to a corpus dir in
# the build tree (the first corpus dir is the one libFuzzer writes to); the
# committed seeds under fuzz/corpus/<target>/ are only read.
set(STANDCAL_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs as a ctest test")
set(STANDCAL_FUZZ_ENV
  "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1"
  "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1"
  "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
set(dict_fuzz_config ${CMAKE_CURRENT_SOURCE_DIR}/dict/yaml.dict)
set(dict_fuzz_calibration ${CMAKE_CURRENT_SOURCE_DIR}/dict/calibration.dict)
set(dict_fuzz_control_request ${CMAKE_CURRENT_SOURCE_DIR}/dict/json.dict)
set(dict_fuzz_device_description ${CMAKE_CURRENT_SOURCE_DIR}/dict/description.dict)
set(dict_fuzz_command_reply ${CMAKE_CURRENT_SOURCE_DIR}/dict/reply.dict)
set(maxlen_fuzz_device_description 4096)
set(maxlen_fuzz_control_request 5000)  # a little past the 4096-byte request limit
math(EXPR STANDCAL_FUZZ_TIMEOUT "${STANDCAL_FUZZ_SECONDS} * 2 + 120")
if(BUILD_TESTING)
  foreach(t fuzz_block_frame fuzz_register_decode fuzz_config fuzz_control_request fuzz_calibration
            fuzz_device_description fuzz_command_reply fuzz_stream_parser)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${t})
    file(MAKE_DIRECTORY ${work})
    set(extra)
    if(DEFINED dict_${t})
      list(APPEND extra -dict=${dict_${t}})
    endif()
    if(DEFINED maxlen_${t})
      list(APPEND extra -max_len=${maxlen_${t}})
    endif()
    add_test(NAME fuzz:${t}
      COMMAND ${t} -max_total_time=${STANDCAL_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
              -print_final_stats=1 ${extra} ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz:${t} PROPERTIES LABELS fuzz
      TIMEOUT ${STANDCAL_FUZZ_TIMEOUT} ENVIRONMENT "${STANDCAL_FUZZ_ENV}")
  endforeach()
endif()
