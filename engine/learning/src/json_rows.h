// Private to engine/learning, for the model files: a matrix as JSON (an
// array of rows of numbers, the layout the GMM, HMM and LSTM files share),
// and a file's text parsed as a JSON object.
#ifndef ANCHORING_LEARNING_SRC_JSON_ROWS_H_
#define ANCHORING_LEARNING_SRC_JSON_ROWS_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "anchoring/core/status.h"

namespace anchoring::learning {

template <typename Derived>
nlohmann::json RowsJson(const Eigen::MatrixBase<Derived>& m) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    out.push_back(std::move(row));
  }
  return out;
}

/// `text` as a JSON object, or DataLoss "<what>not JSON: <why>" or
/// "<what>not a JSON object" (`what` is e.g. "gmm: " or "lstm: model is ").
inline Result<nlohmann::json> ParseObject(const std::string& text, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return DataLossError(what + "not JSON: " + e.what());
  }
  if (!j.is_object()) return DataLossError(what + "not a JSON object");
  return j;
}

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_SRC_JSON_ROWS_H_
