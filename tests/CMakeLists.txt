# Tests mirror the source tree. Labels: unit, api, smoke (and slow).
# Tests that read ../shared/data skip, saying so, when it is absent.
add_subdirectory(testing)
add_subdirectory(engine/core)
add_subdirectory(engine/sensor)
add_subdirectory(engine/sim)
add_subdirectory(engine/perception)
add_subdirectory(engine/anchors)
add_subdirectory(engine/history)
add_subdirectory(engine/learning)
add_subdirectory(engine/affordance)
add_subdirectory(engine/pipeline)
add_subdirectory(server)
add_subdirectory(smoke)
