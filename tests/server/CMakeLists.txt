anchoring_add_test(server_api_health_test SRCS api_health_test.cc DEPS anchoring::server anchoring::client LABEL api)
