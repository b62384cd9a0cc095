# testing: helpers shared by the tests (shared-data lookup, fixture builders).
anchoring_add_library(testing
  SRCS    src/data.cc src/onnx_writer.cc
  PUBLIC  anchoring::core GTest::gtest)
target_compile_definitions(anchoring_testing PRIVATE
  ANCHORING_SHARED_DATA_DIR="${ANCHORING_SHARED_DATA_DIR}")
