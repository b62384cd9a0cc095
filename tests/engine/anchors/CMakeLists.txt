anchoring_add_test(anchors_matching_test SRCS matching_test.cc DEPS anchoring::anchors LABEL unit)
anchoring_add_test(anchors_anchorer_test SRCS anchorer_test.cc DEPS anchoring::anchors LABEL unit)
