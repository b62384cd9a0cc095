anchoring_add_test(sim_renderer_test SRCS renderer_test.cc DEPS anchoring::sim LABEL unit)
anchoring_add_test(sim_scenario_test SRCS scenario_test.cc DEPS anchoring::sim LABEL unit)
anchoring_add_test(sim_source_test SRCS sim_source_test.cc DEPS anchoring::sim LABEL unit)
anchoring_add_test(sim_truth_json_test SRCS truth_json_test.cc DEPS anchoring::sim nlohmann_json::nlohmann_json LABEL unit)
