# cli: anchord's command line (serve, and later simulate, segment, bench,
# evaluate, ...), its flags and JSON config file.
# Depends on: server, pipeline. Boost.Program_options and nlohmann-json PRIVATE.
anchoring_add_library(cli
  SRCS    src/cli.cc src/config.cc src/serve.cc
  PUBLIC  anchoring::server anchoring::pipeline
  PRIVATE Boost::program_options nlohmann_json::nlohmann_json)
target_compile_definitions(anchoring_cli PRIVATE ANCHORING_VERSION="${PROJECT_VERSION}")
