# storage: thin RAII over SQLite for the modules that keep tables in the
# daemon's database file (history, affordance).
# Depends on: core. SQLite PUBLIC (the wrapper's header includes sqlite3.h).
anchoring_add_library(storage
  SRCS    src/sqlite.cc
  PUBLIC  anchoring::core SQLite::SQLite3)
