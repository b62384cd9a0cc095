anchoring_add_test(history_store_test SRCS store_test.cc DEPS anchoring::history LABEL unit)
