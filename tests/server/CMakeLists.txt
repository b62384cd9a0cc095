anchoring_add_test(server_api_health_test SRCS api_health_test.cc DEPS anchoring::server anchoring::client LABEL api)
anchoring_add_test(server_api_anchors_test SRCS api_anchors_test.cc DEPS anchoring::server anchoring::client LABEL api)
anchoring_add_test(server_api_actions_test SRCS api_actions_test.cc DEPS anchoring::server anchoring::client LABEL api)
anchoring_add_test(server_api_affordances_test SRCS api_affordances_test.cc DEPS anchoring::server anchoring::client LABEL api)
