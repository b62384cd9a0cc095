# server: the HTTP API on Boost.Beast over the pipeline's thread-safe queries.
# Depends on: pipeline. Boost (Beast/Asio) and nlohmann-json are PRIVATE.
anchoring_add_library(server
  SRCS    src/server.cc src/listener.cc src/http_session.cc src/router.cc src/errors.cc src/json_codec.cc
          src/routes.cc src/metrics.cc src/event_hub.cc src/websocket_session.cc src/stream_codec.cc
          src/handlers/health.cc src/handlers/metrics.cc src/handlers/anchors.cc src/handlers/actions.cc src/handlers/affordances.cc
  PUBLIC  anchoring::pipeline
  PRIVATE Boost::headers nlohmann_json::nlohmann_json)

add_subdirectory(cli)

# The daemon itself: thin, all of it is in the libraries above.
add_executable(anchord main.cc)
target_link_libraries(anchord PRIVATE anchoring::cli)
