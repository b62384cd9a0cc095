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
set_tests_properties(smoke_api_integration PROPERTIES LABELS smoke SKIP_RETURN_CODE 77 TIMEOUT 300)
