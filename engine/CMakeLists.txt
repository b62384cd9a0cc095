# The engine, top to bottom in data-flow order; a module depends only on
# modules above it (see README.md, Architecture).
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(sensor)
add_subdirectory(sim)
add_subdirectory(perception)
add_subdirectory(anchors)
add_subdirectory(history)
add_subdirectory(learning)
add_subdirectory(language)
add_subdirectory(affordance)
add_subdirectory(pipeline)
