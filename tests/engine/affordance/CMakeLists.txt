anchoring_add_test(affordance_knowledge_base_test SRCS knowledge_base_test.cc DEPS anchoring::affordance LABEL unit)
anchoring_add_test(affordance_conceptnet_client_test SRCS conceptnet_client_test.cc DEPS anchoring::affordance LABEL unit)
anchoring_add_test(affordance_conceptnet_cache_test SRCS conceptnet_cache_test.cc DEPS anchoring::affordance LABEL unit)
anchoring_add_test(affordance_conceptnet_test SRCS conceptnet_test.cc DEPS anchoring::affordance LABEL unit)
