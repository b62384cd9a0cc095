# learning: action models on anchor trajectories (paper §3.3, §4.1-4.3):
# preprocessing, HMM with GMM-discretised observations, conditional RBM,
# LSTM, behind one ActionModel interface; saved as versioned JSON files;
# online recognition on pairs of moving anchors.
# Depends on: core. Eigen PUBLIC (through core); nlohmann-json PRIVATE.
anchoring_add_library(learning
  SRCS    src/preprocess.cc src/experiment.cc src/model.cc src/gmm.cc src/hmm.cc src/crbm.cc src/lstm.cc src/recognizer.cc
  PUBLIC  anchoring::core
  PRIVATE nlohmann_json::nlohmann_json)
