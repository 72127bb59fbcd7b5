headstart_add_test(integration_test SOURCES run_test.cpp bad_input_test.cpp head_test.cpp dribble_test.cpp export_test.cpp report_test.cpp LIBS headstart::io)
add_dependencies(integration_test headstart)
headstart_add_test(integration_resume_test SOURCES resume_test.cpp LIBS headstart::io)
add_dependencies(integration_resume_test headstart)
headstart_add_test(integration_run_folder_test SOURCES run_folder_test.cpp LIBS headstart::io)
add_dependencies(integration_run_folder_test headstart)
headstart_add_test(integration_shard_test SOURCES shard_test.cpp LIBS headstart::io)
add_dependencies(integration_shard_test headstart)
# A sweep on a real single-node Slurm (skipped, exit 77, only where Slurm cannot be installed or run).
foreach(_mode sweep preempt)
  add_test(NAME integration_slurm.${_mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:headstart> ${PROJECT_SOURCE_DIR} ${_mode})
  set_tests_properties(integration_slurm.${_mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK slurm)
endforeach()
