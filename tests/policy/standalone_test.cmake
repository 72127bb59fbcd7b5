# The robot side needs nothing but a C++17 compiler: compile include/headstart/policy.hpp alone and
# tools/robot_policy.cpp with -std=c++17 -Wall -Wextra -pedantic -Werror and only -Iinclude, with
# and without -fno-exceptions, then run both builds of robot_policy on policies exported by the
# farm and compare with the farm's answers. -ffast-math must be refused at compile time.
# Variables: CXX, SOURCE_DIR, WORK_DIR, FIXTURE.

# check(MESSAGE CONDITION...): fails the test with MESSAGE unless CONDITION holds.
function(check message)
  if(NOT (${ARGN}))
    message(FATAL_ERROR "${message}")
  endif()
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")
set(flags -std=c++17 -Wall -Wextra -pedantic -Werror "-I${SOURCE_DIR}/include")

# 1. The header includes only standard headers and compiles on its own (also with -Wshadow and
#    -Wconversion, so robot code built with stricter warnings accepts it).
file(STRINGS "${SOURCE_DIR}/include/headstart/policy.hpp" includes REGEX "^[ \t]*#[ \t]*include")
foreach(line IN LISTS includes)
  if(NOT line MATCHES "^#include <[a-z_]+>$")
    message(FATAL_ERROR "policy.hpp may include standard headers only, found: ${line}")
  endif()
endforeach()
file(WRITE "${WORK_DIR}/header_only.cpp" "#include \"headstart/policy.hpp\"\n")
foreach(mode "" -fno-exceptions)
  execute_process(COMMAND "${CXX}" ${flags} -Wshadow -Wconversion ${mode} -c "${WORK_DIR}/header_only.cpp"
                          -o "${WORK_DIR}/header_only.o"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  check("policy.hpp does not compile alone (${mode}):\n${out}" rc EQUAL 0)
endforeach()
foreach(mode -ffast-math -ffinite-math-only)
  execute_process(COMMAND "${CXX}" ${flags} ${mode} -c "${WORK_DIR}/header_only.cpp"
                          -o "${WORK_DIR}/header_only.o"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  string(FIND "${out}" "without -ffast-math" found)
  check("policy.hpp must refuse ${mode} with its #error, got rc ${rc}:\n${out}" NOT rc EQUAL 0 AND found GREATER -1)
endforeach()

# 2. Policies exported by the farm, with the farm's answers.
execute_process(COMMAND "${FIXTURE}" "${WORK_DIR}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
check("policy_fixture failed:\n${out}" rc EQUAL 0)

# 3. The example program, in both modes, through the same checks.
foreach(mode exceptions no-exceptions)
set(robot_policy "${WORK_DIR}/robot_policy-${mode}")
set(mode_flags "")
if(mode STREQUAL "no-exceptions")
  set(mode_flags -fno-exceptions)
endif()
execute_process(COMMAND "${CXX}" ${flags} ${mode_flags} -O2 "${SOURCE_DIR}/tools/robot_policy.cpp"
                        -o "${robot_policy}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
check("tools/robot_policy.cpp does not compile (${mode}):\n${out}" rc EQUAL 0)

execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/tabular.policy"
                INPUT_FILE "${WORK_DIR}/tabular_obs.txt"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
check("robot_policy on tabular.policy exited ${rc}:\n${err}" rc EQUAL 0)
file(READ "${WORK_DIR}/tabular_expected.txt" expected)
check("robot_policy's tabular answers differ from the farm's:\n--- got\n${out}\n--- expected\n${expected}" out STREQUAL expected)

execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/fourier.policy"
                INPUT_FILE "${WORK_DIR}/fourier_obs.txt"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
check("robot_policy on fourier.policy exited ${rc}:\n${err}" rc EQUAL 0)
string(REGEX REPLACE "([a-z0-9_]+)[^\n]*\n" "\\1\n" actions "${out}")
file(READ "${WORK_DIR}/fourier_expected_actions.txt" expected)
check("robot_policy's Fourier greedy actions differ from the farm's:\n--- got\n${actions}\n--- expected\n${expected}" actions STREQUAL expected)
string(REGEX MATCHALL "[^\n]+" lines "${out}")
list(GET lines 0 first)
string(REGEX MATCHALL "[^ ]+" fields "${first}")
list(LENGTH fields field_count)
check("robot_policy should print an action and 5 Q values, got: ${first}" field_count EQUAL 6)

# 4. A damaged file: a message and exit code 1; a bad observation line: reported, exit code 3.
execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/corrupt.policy"
                INPUT_FILE "${WORK_DIR}/tabular_obs.txt"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
check("robot_policy on a damaged file exited ${rc}" rc EQUAL 1)
string(FIND "${err}" "checksum mismatch" found)
check("robot_policy should report the checksum mismatch, said: ${err}" found GREATER -1)
string(LENGTH "${out}" printed)
check("robot_policy printed answers for a damaged file: ${out}" printed EQUAL 0)

file(WRITE "${WORK_DIR}/bad_obs.txt" "0.1 0.5 0.2\n0.1 0.5\n0.1 0.5 nan\n0.1 0.5 0.2 | dance\n0.1 0.5 0.2\n")
execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/tabular.policy"
                INPUT_FILE "${WORK_DIR}/bad_obs.txt"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
check("robot_policy with bad observation lines exited ${rc}" rc EQUAL 3)
string(REGEX MATCHALL "[^\n]+" lines "${out}")
list(LENGTH lines line_count)
check("robot_policy should answer the 2 good lines, printed: ${out}" line_count EQUAL 2)
foreach(part "line 2" "line 3" "line 4" "dance")
  string(FIND "${err}" "${part}" found)
  check("robot_policy should report '${part}', said: ${err}" found GREATER -1)
endforeach()

execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/missing.policy"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
check("robot_policy on a missing file exited ${rc}" rc EQUAL 1)

# 5. Bad numbers: a NUL byte inside a number and an overflow to inf are rejected lines (exit 3).
execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/tabular.policy"
                INPUT_FILE "${WORK_DIR}/nul_obs.txt"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
check("robot_policy with a NUL and an overflowing number exited ${rc}: ${err}" rc EQUAL 3)
string(REGEX MATCHALL "[^\n]+" lines "${out}")
list(LENGTH lines line_count)
check("robot_policy should answer the 2 good lines of nul_obs.txt, printed: ${out}" line_count EQUAL 2)
foreach(part "line 2: '0.5\\07' is not a number" "line 3: '1e999' is beyond the range")
  string(FIND "${err}" "${part}" found)
  check("robot_policy should report \"${part}\", said: ${err}" found GREATER -1)
endforeach()

# 6. Files that are no policy are refused before they are read; write errors exit 1.
foreach(file /dev/zero "${WORK_DIR}/huge.policy" "${WORK_DIR}")
  execute_process(COMMAND "${robot_policy}" "${file}" --info
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 20)
  check("robot_policy on ${file} exited ${rc}: ${err}" rc EQUAL 1)
  string(FIND "${err}" "${file}" found)
  check("robot_policy should name ${file}, said: ${err}" found GREATER -1)
endforeach()
if(EXISTS /dev/full)
  execute_process(COMMAND "${robot_policy}" "${WORK_DIR}/tabular.policy"
                  INPUT_FILE "${WORK_DIR}/tabular_obs.txt" OUTPUT_FILE /dev/full
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  check("robot_policy writing to /dev/full exited ${rc}: ${err}" rc EQUAL 1)
  string(FIND "${err}" "cannot write" found)
  check("robot_policy should report the write error, said: ${err}" found GREATER -1)
endif()
endforeach()
message(STATUS "robot-side policy reader: standalone builds (with and without exceptions) and answers OK")
