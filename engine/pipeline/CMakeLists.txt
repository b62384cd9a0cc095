# pipeline: the one place that wires the stages and owns their threads; also
# turns --source specs into FrameSources.
# Depends on: core, sensor, sim (and every later engine module).
anchoring_add_library(pipeline
  SRCS    src/engine.cc src/source_factory.cc
  PUBLIC  anchoring::core anchoring::sensor anchoring::sim)
