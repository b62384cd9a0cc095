# sim: the simulated tabletop kitchen. A ray-casting renderer of organized
# RGB-D frames with a structured-light sensor's noise, the twelve object
# categories, scripted scenarios of the five actions with a hand and arm,
# ground truth per frame (and as JSON), SimSource (`--source sim`) and the
# PCD recorder behind `anchord simulate`.
# Depends on: core, sensor (PUBLIC: FrameSource). PCL io (PCD writing) and
# nlohmann-json (truth.json) are PRIVATE.
anchoring_add_library(sim
  SRCS    src/random.cc src/scene.cc src/shapes.cc src/intersect.cc src/texture.cc src/renderer.cc
          src/motion.cc src/scenario.cc src/actions/pour.cc src/actions/stir.cc src/actions/put.cc
          src/actions/grate.cc src/actions/slice.cc src/sim_source.cc src/truth_json.cc src/record.cc
  PUBLIC  anchoring::core anchoring::sensor
  PRIVATE pcl_io pcl_common nlohmann_json::nlohmann_json)
target_include_directories(anchoring_sim SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
