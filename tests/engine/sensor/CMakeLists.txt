anchoring_add_test(sensor_player_test SRCS player_test.cc DEPS anchoring::sensor LABEL unit)
anchoring_add_test(sensor_recorded_sources_test SRCS recorded_sources_test.cc DEPS anchoring::sensor LABEL unit)
