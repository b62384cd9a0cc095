// Private to engine/learning: a matrix as JSON, an array of rows of numbers,
// the layout the GMM, HMM and LSTM model files share.
#ifndef ANCHORING_LEARNING_SRC_JSON_ROWS_H_
#define ANCHORING_LEARNING_SRC_JSON_ROWS_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>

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

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_SRC_JSON_ROWS_H_
