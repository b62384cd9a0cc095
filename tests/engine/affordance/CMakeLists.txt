anchoring_add_test(affordance_knowledge_base_test SRCS knowledge_base_test.cc DEPS anchoring::affordance LABEL unit)
anchoring_add_test(affordance_feedback_test SRCS feedback_test.cc DEPS anchoring::affordance LABEL unit)
