# testing: helpers shared by the tests (shared-data lookup, fixture builders,
# a fake ConceptNet web API on loopback).
anchoring_add_library(testing
  SRCS    src/data.cc src/onnx_writer.cc src/fake_conceptnet.cc
  PUBLIC  anchoring::core anchoring::affordance GTest::gtest
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(anchoring_testing PRIVATE
  ANCHORING_SHARED_DATA_DIR="${ANCHORING_SHARED_DATA_DIR}")
