anchoring_add_test(pipeline_bimacs_anchoring_test SRCS bimacs_anchoring_test.cc DEPS anchoring::pipeline LABEL unit)
