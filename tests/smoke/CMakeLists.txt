# Smoke tests run the real anchord binary as a user would (loopback only).
# Exit code 77 means skipped (data absent).
foreach(script cli_usage serve_pcd serve_openni2_no_device crash_safety learning_cli serve_actions_loading conceptnet_cli serve_security)
  add_test(NAME smoke_${script}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh $<TARGET_FILE:anchord> ${ANCHORING_SHARED_DATA_DIR})
  set_tests_properties(smoke_${script} PROPERTIES LABELS smoke SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()

# Issue "The service": the curl-scripted end-to-end test (clients/curl, the
# example planner) on the real anchord and the simulated kitchen.
add_test(NAME smoke_api_integration
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/api_integration.sh $<TARGET_FILE:anchord> ${ANCHORING_SHARED_DATA_DIR}
                 $<TARGET_FILE:anchord-planner>)
# RUN_SERIAL: the daemon plays the kitchen in real time (30 Hz), and beside
# another test on the machine's 2 cores it drops frames, so the anchors it
# learns its two-episode model from, and the live stir answer, change
# (README, Known gaps: it failed 1 of 4 whole `ctest -j2` runs in session 19
# and the first of session 20, and passed alone).
set_tests_properties(smoke_api_integration PROPERTIES LABELS smoke SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
