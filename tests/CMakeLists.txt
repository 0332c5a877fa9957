# Catch2 v2 tests, one executable per component, registered with ctest. The
# sources mirror the product: tests/<part>/ holds the tests of <part>
# (docs/architecture.md); tests/support/ what several share; tests/e2e/ the
# real binaries against standsim.
add_library(standcal_catch_main STATIC support/catch_main.cpp)
target_link_libraries(standcal_catch_main PUBLIC Catch2::Catch2)
include_directories(${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/support)
include(Catch)
set(STANDCAL_TEST_DATA_DIR ${CMAKE_SOURCE_DIR})
# Registers a Catch2 executable's cases with ctest, labelled by length: cases
# tagged [long] (whole plan searches, whole fault/guarantee runs; the longest
# tenth of the suite) get the ctest label "long", all others "short" (or "normal-only", below). The
# sanitized stage runs the short ones (scripts/test-sanitized.sh,
# docs/reliability.md); the normal stage the rest (scripts/test.sh).
# `-w NoTests`: a ctest test whose name matches no case fails instead of
# passing with "No tests ran" (a ';' in a case's name cuts its ctest name,
# which then matched nothing and passed; no case name has one now).
#
# The sanitized stage runs the short cases of the test binaries listed in
# STANDCAL_SANITIZED_TESTS: the parts that parse bytes from outside (device
# streams and replies, files, the control socket), keep data (store, reports,
# calibration files) or solve (the estimator's own simplex), and the CLI.
# Only those keep the label "short"; the short cases of the other binaries
# (the run loop's in-process cases, the e2e runs of the real binaries) get
# the label "normal-only" and run in the normal stage, so each case runs
# once (docs/reliability.md, "In CI": why, and what they cost under ASan).
# `sanitized_tests` builds exactly what the sanitized stage runs.
set(STANDCAL_SANITIZED_TESTS test_common test_calibration test_estimator test_drivers test_sim test_daemon test_apps)
add_custom_target(sanitized_tests)
function(standcal_discover_tests target)
  cmake_parse_arguments(D "" "TEST_PREFIX" "PROPERTIES" ${ARGN})
  set(short_label normal-only)
  if(target IN_LIST STANDCAL_SANITIZED_TESTS)
    set(short_label short)
    add_dependencies(sanitized_tests ${target})
  endif()
  catch_discover_tests(${target} TEST_SPEC "~[long]" TEST_PREFIX "${D_TEST_PREFIX}" EXTRA_ARGS -w NoTests
                       PROPERTIES ${D_PROPERTIES} LABELS ${short_label})
  catch_discover_tests(${target} TEST_SPEC "[long]" TEST_PREFIX "${D_TEST_PREFIX}" EXTRA_ARGS -w NoTests
                       PROPERTIES ${D_PROPERTIES} LABELS long)
endfunction()
foreach(part common calibration estimator drivers sim daemon runloop e2e apps package architecture)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
  endif()
endforeach()
