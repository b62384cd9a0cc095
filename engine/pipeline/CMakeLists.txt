# pipeline: the one place that wires the stages (source -> perception ->
# anchoring -> history) and owns their threads; also turns --source specs into
# FrameSources.
# Depends on: core, sensor, sim, perception, anchors, history, learning, language, affordance.
# nlohmann-json PRIVATE.
anchoring_add_library(pipeline
  SRCS    src/engine.cc src/source_factory.cc src/classifier_training.cc src/evaluation.cc src/action_dataset.cc
          src/action_model_training.cc src/real_actions.cc src/planner.cc src/training_jobs.cc src/camera_view.cc
          src/tracking_evaluation.cc
  PUBLIC  anchoring::core anchoring::sensor anchoring::sim anchoring::perception anchoring::anchors
          anchoring::history anchoring::learning anchoring::language anchoring::affordance
  PRIVATE nlohmann_json::nlohmann_json)
