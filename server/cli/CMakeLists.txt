# cli: anchord's command line (serve, simulate, bench, and later segment,
# evaluate, ...), its flags and JSON config file.
# Depends on: server, pipeline, sim (simulate, bench sim). Boost.Program_options
# and nlohmann-json PRIVATE.
anchoring_add_library(cli
  SRCS    src/cli.cc src/conceptnet.cc src/evaluate_real.cc src/models.cc src/config.cc src/serve.cc src/simulate.cc src/bench.cc src/bench_perception.cc src/bench_history.cc src/bench_conceptnet.cc src/bench_api.cc
          src/segment.cc src/evaluate.cc src/dataset.cc src/learning.cc src/bench_learning.cc
  PUBLIC  anchoring::server anchoring::pipeline
  PRIVATE anchoring::sim anchoring::client Boost::headers anchoring::perception anchoring::affordance Boost::program_options nlohmann_json::nlohmann_json)
# The dashboard is served from the source tree's web/ unless --web-root says
# otherwise (an installed daemon points it at its copy of web/).
target_compile_definitions(anchoring_cli PRIVATE ANCHORING_VERSION="${PROJECT_VERSION}"
                           ANCHORING_WEB_ROOT="${PROJECT_SOURCE_DIR}/web")
