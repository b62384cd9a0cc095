anchoring_add_test(core_status_test SRCS status_test.cc DEPS anchoring::core LABEL unit)
anchoring_add_test(core_time_test SRCS time_test.cc DEPS anchoring::core LABEL unit)
anchoring_add_test(core_frame_test SRCS frame_test.cc DEPS anchoring::core LABEL unit)
anchoring_add_test(core_log_test SRCS log_test.cc DEPS anchoring::core LABEL unit)
