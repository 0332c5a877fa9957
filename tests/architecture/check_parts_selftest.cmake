# check_parts.cmake on small trees of its own, so that the architecture test
# is known to fail when a part depends upward or a folder grows too large:
#   - a tree that follows the layering passes;
#   - checks including a run header, store linking standcal::report, and a
#     folder of 41 source files each fail with the violation named.
# -DCHECK=<path of check_parts.cmake> -DWORK=<scratch directory>.
cmake_minimum_required(VERSION 3.25)
if(NOT CHECK OR NOT WORK)
  message(FATAL_ERROR "usage: cmake -DCHECK=check_parts.cmake -DWORK=DIR -P check_parts_selftest.cmake")
endif()

set(failures 0)
# Runs the check on `tree`; `expect`: PASS, or a regular expression its
# output must match when it fails.
function(expect_check name tree expect)
  execute_process(COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${tree} -P ${CHECK}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(text "${out}${err}")
  if(expect STREQUAL "PASS")
    if(NOT rc EQUAL 0)
      message(STATUS "selftest ${name}: expected to pass, failed:\n${text}")
      math(EXPR failures "${failures} + 1")
    endif()
  elseif(rc EQUAL 0 OR NOT text MATCHES "${expect}")
    message(STATUS "selftest ${name}: expected a failure matching '${expect}', got (exit ${rc}):\n${text}")
    math(EXPR failures "${failures} + 1")
  endif()
  set(failures ${failures} PARENT_SCOPE)
endfunction()

# A tree that follows the layering: run uses report and checks; checks uses settings.
function(make_good_tree root)
  file(REMOVE_RECURSE ${root})
  file(WRITE ${root}/daemon/checks/src/a.cpp "#include \"standcal/settings/check_options.hpp\"\n")
  file(WRITE ${root}/daemon/checks/CMakeLists.txt "target_link_libraries(standcal_checks PUBLIC standcal::settings)\n")
  file(WRITE ${root}/daemon/run/src/b.cpp "#include \"standcal/report/report.hpp\"\n#include \"standcal/checks/dwell_checks.hpp\"\n")
  file(WRITE ${root}/daemon/store/CMakeLists.txt "# standcal::report is named in a comment only\nadd_library(standcal_store a.cpp)\n")
  file(WRITE ${root}/apps/standcal/main.cpp "#include \"standcal/service/queue_daemon.hpp\"\n")
endfunction()

make_good_tree(${WORK}/good)
expect_check(good ${WORK}/good PASS)

make_good_tree(${WORK}/upward_include)
file(APPEND ${WORK}/upward_include/daemon/checks/src/a.cpp "#include \"standcal/run/run.hpp\"\n")
expect_check(upward_include ${WORK}/upward_include "daemon/checks/src/a.cpp \\(checks\\) includes standcal/run/run.hpp")

make_good_tree(${WORK}/upward_link)
file(APPEND ${WORK}/upward_link/daemon/store/CMakeLists.txt "target_link_libraries(standcal_store PUBLIC standcal::report)\n")
expect_check(upward_link ${WORK}/upward_link "daemon/store/CMakeLists.txt \\(store\\) links standcal::report")

make_good_tree(${WORK}/sim_outside_hardware)
file(WRITE ${WORK}/sim_outside_hardware/daemon/run/src/c.cpp "#include \"standcal/sim/in_process_rig.hpp\"\n")
expect_check(sim_outside_hardware ${WORK}/sim_outside_hardware "\\(run\\) includes standcal/sim/in_process_rig.hpp")

make_good_tree(${WORK}/too_many_files)
foreach(i RANGE 1 41)
  file(WRITE ${WORK}/too_many_files/tests/flat/t${i}_test.cpp "// ${i}\n")
endforeach()
expect_check(too_many_files ${WORK}/too_many_files "folder tests/flat/ holds 41 source files")

file(REMOVE_RECURSE ${WORK})
if(failures GREATER 0)
  message(FATAL_ERROR "check_parts selftest: ${failures} case(s) failed")
endif()
message(STATUS "check_parts selftest: the check passes a layered tree and names every violation")
