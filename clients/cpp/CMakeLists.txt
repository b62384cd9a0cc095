# client: a small synchronous C++ client of the HTTP API (used by the API tests).
# Depends on: core. Boost (Beast) PRIVATE; nlohmann-json PUBLIC (in the header).
anchoring_add_library(client
  SRCS    src/client.cc
  PUBLIC  anchoring::core nlohmann_json::nlohmann_json
  PRIVATE Boost::headers)

# The example planner (README, API): asks which anchor is being stirred.
add_executable(anchord-planner examples/planner.cc)
target_link_libraries(anchord-planner PRIVATE anchoring::client)
