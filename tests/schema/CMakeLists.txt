# The JSON Schema validator of tests/testing, and schema/api/openapi.json
# itself (its examples against their schemas, the error schema kept in step).
anchoring_add_test(schema_json_schema_test SRCS json_schema_test.cc LABEL unit)
anchoring_add_test(schema_openapi_test SRCS openapi_test.cc LABEL unit)
target_compile_definitions(schema_openapi_test PRIVATE ANCHORING_SCHEMA_DIR="${PROJECT_SOURCE_DIR}/schema/api")
