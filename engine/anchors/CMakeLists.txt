# anchors: anchoring management (paper §3.2, §4.4): Eq. 1 and Eq. 2 matching,
# acquire / re-acquire / track, lifespans, symbols. Pure: no I/O, no threads.
# Depends on: core.
anchoring_add_library(anchors
  SRCS    src/matching.cc src/anchor.cc src/anchorer.cc
  PUBLIC  anchoring::core)
