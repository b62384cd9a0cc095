anchoring_add_test(language_parser_test SRCS parser_test.cc DEPS anchoring::language LABEL unit)
