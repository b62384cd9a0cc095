# language: English sentences and questions about the kitchen, parsed into
# action classes, object categories and roles (issue 8: sentence labelling,
# planner questions). Pure functions over a small documented lexicon; no I/O.
# Depends on: core.
anchoring_add_library(language
  SRCS    src/lexicon.cc src/parser.cc
  PUBLIC  anchoring::core)
