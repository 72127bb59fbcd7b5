# Run at every build (cmake -P): writes OUT, a header with the git commit of SOURCE_DIR and whether
# tracked files differ from it, rewriting OUT only when that changes so nothing rebuilds otherwise.
execute_process(COMMAND git -C "${SOURCE_DIR}" rev-parse HEAD
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE commit_result)
execute_process(COMMAND git -C "${SOURCE_DIR}" status --porcelain --untracked-files=no
                OUTPUT_VARIABLE status ERROR_QUIET RESULT_VARIABLE status_result)
if(NOT commit_result EQUAL 0)
  set(commit "unknown")
endif()
if(NOT status_result EQUAL 0)
  set(dirty "unknown")
elseif(status STREQUAL "")
  set(dirty "false")
else()
  set(dirty "true")
endif()
file(WRITE "${OUT}.tmp" "#define HEADSTART_GIT_COMMIT \"${commit}\"\n#define HEADSTART_GIT_DIRTY \"${dirty}\"\n")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
