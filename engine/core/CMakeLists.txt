# core: value types (Frame, Percept, ids), Status/Result, Time/Clock, logging.
# Depends on: Eigen (PUBLIC, in Frame and Percept). Every other module depends on core.
anchoring_add_library(core
  SRCS    src/status.cc src/time.cc src/frame.cc src/percept.cc src/log.cc
  PUBLIC  Eigen3::Eigen Threads::Threads)
