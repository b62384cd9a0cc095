# testing: helpers shared by the tests (shared-data lookup, fixture builders,
# a fake ConceptNet web API on loopback, a JSON Schema validator).
anchoring_add_library(testing
  SRCS    src/data.cc src/onnx_writer.cc src/fake_conceptnet.cc src/json_schema.cc
  PUBLIC  anchoring::core anchoring::affordance GTest::gtest nlohmann_json::nlohmann_json  # json_schema.h
  PRIVATE Threads::Threads)
target_compile_definitions(anchoring_testing PRIVATE
  ANCHORING_SHARED_DATA_DIR="${ANCHORING_SHARED_DATA_DIR}")
