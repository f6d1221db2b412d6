# Runs a command and checks its exit code and output (stdout and stderr together):
#   cmake -DCOMMAND="prog|arg 1|arg2" -DEXPECT_CODE=2 -DEXPECT_REGEX="unknown flag" -P check_command.cmake
# COMMAND separates the program and its arguments with '|' so that arguments may hold
# spaces and add_test need not escape list separators.
foreach(var COMMAND EXPECT_CODE EXPECT_REGEX)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_command.cmake: -D${var}=... is required")
  endif()
endforeach()
# REQUIRE_PATH (optional): real data the command reads. When it is missing the test is
# skipped (ctest's SKIP_REGULAR_EXPRESSION matches the line below), or fails with
# LCEC_REQUIRE_REAL_DATA=1 in the environment, as the doctest cases do (tests/test_data.hpp).
if(REQUIRE_PATH AND NOT EXISTS "${REQUIRE_PATH}")
  if("$ENV{LCEC_REQUIRE_REAL_DATA}" STREQUAL "1")
    message(FATAL_ERROR "real data required but not found at ${REQUIRE_PATH}")
  endif()
  message(STATUS "lcec-test-skipped: real data not found at ${REQUIRE_PATH} (set LCEC_DATA_DIR's folder beside the checkout)")
  return()
endif()
string(REPLACE "|" ";" command "${COMMAND}")
execute_process(COMMAND ${command} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(output "${out}${err}")
if(NOT code STREQUAL EXPECT_CODE)
  message(FATAL_ERROR "'${COMMAND}' exited with ${code}, expected ${EXPECT_CODE}; output:\n${output}")
endif()
if(NOT output MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "the output of '${COMMAND}' does not match '${EXPECT_REGEX}':\n${output}")
endif()
message(STATUS "exit ${code}, output matches '${EXPECT_REGEX}'")
