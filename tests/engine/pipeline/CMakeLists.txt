anchoring_add_test(pipeline_bimacs_anchoring_test SRCS bimacs_anchoring_test.cc DEPS anchoring::pipeline LABEL unit)
anchoring_add_test(pipeline_builtin_classifier_sim_test SRCS builtin_classifier_sim_test.cc DEPS anchoring::pipeline LABEL unit)
anchoring_add_test(pipeline_perception_sim_test SRCS perception_sim_test.cc DEPS anchoring::pipeline LABEL unit)
anchoring_add_test(pipeline_evaluation_test SRCS evaluation_test.cc DEPS anchoring::pipeline LABEL unit)
