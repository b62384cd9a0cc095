#include "anchoring/learning/experiment.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

namespace anchoring::learning {

const char* SplitName(Split s) { return s == Split::kRandom ? "random" : "by-scenario"; }

Participants CountParticipants(const std::vector<LabelledTrajectory>& episodes, const std::vector<std::string>& classes) {
  std::map<std::string, int> named;  // per class: episodes that name both categories
  Participants out;
  for (const LabelledTrajectory& e : episodes) {
    if (e.categories.size() != 2 || e.categories[0].empty() || e.categories[1].empty() || e.label < 0 ||
        static_cast<std::size_t>(e.label) >= classes.size())
      continue;
    const std::string& action = classes[static_cast<std::size_t>(e.label)];
    ++named[action];
    out[action][std::minmax(e.categories[0], e.categories[1])] += 1.0;
  }
  for (auto& [action, pairs] : out)
    for (auto& [pair, share] : pairs) share /= named[action];
  return out;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// Sizes of the three parts of n items: at least one each when n >= 3.
void PartSizes(std::size_t n, double train, double validation, std::size_t& n_train, std::size_t& n_val) {
  n_val = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(validation * n)));
  n_train = std::min(n - n_val - 1, static_cast<std::size_t>(std::lround(train * n)));
}

// The episode from `share` of its duration on (at least its last 2 samples).
Trajectory LateStart(const Trajectory& tr, double share) {
  if (tr.t.size() < 3) return tr;
  const double from = tr.t.front() + share * (tr.t.back() - tr.t.front());
  std::size_t first = 0;
  while (first + 2 < tr.t.size() && tr.t[first] < from) ++first;
  Trajectory out;
  out.t.assign(tr.t.begin() + static_cast<std::ptrdiff_t>(first), tr.t.end());
  out.a.assign(tr.a.begin() + static_cast<std::ptrdiff_t>(first), tr.a.end());
  out.b.assign(tr.b.begin() + static_cast<std::ptrdiff_t>(first), tr.b.end());
  return out;
}

}  // namespace

Result<PreparedData> Prepare(const std::vector<LabelledTrajectory>& episodes, const ProtocolOptions& o) {
  if (o.rotations < 1) return InvalidArgumentError("protocol: rotations must be at least 1");
  if (!(o.train_fraction > 0 && o.validation_fraction > 0 && o.train_fraction + o.validation_fraction < 1))
    return InvalidArgumentError("protocol: train and validation fractions must be positive and leave a test part");
  for (const LabelledTrajectory& e : episodes)
    if (e.label < 0) return InvalidArgumentError("protocol: episode '" + e.group + "' has no label");
  // Items to split: (episode, rotation) pairs for kRandom, episodes for kByScenario.
  std::vector<std::string> groups;
  for (const LabelledTrajectory& e : episodes)
    if (std::find(groups.begin(), groups.end(), e.group) == groups.end()) groups.push_back(e.group);
  const std::size_t items = o.split == Split::kRandom ? episodes.size() * o.rotations : groups.size();
  if (items < 3)
    return InvalidArgumentError("protocol: " + std::to_string(items) + " items to split, at least 3 needed (" +
                                SplitName(o.split) + " split)");
  std::vector<std::size_t> order(items);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(o.seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::size_t n_train = 0, n_val = 0;
  PartSizes(items, o.train_fraction, o.validation_fraction, n_train, n_val);
  std::vector<int> part(items);  // 0 train, 1 validation, 2 test
  for (std::size_t i = 0; i < items; ++i) part[order[i]] = i < n_train ? 0 : i < n_train + n_val ? 1 : 2;

  for (double share : o.late_starts)
    if (!(share > 0 && share < 1)) return InvalidArgumentError("protocol: a late start must be in (0, 1)");
  struct Item {
    std::size_t episode;
    int rotation;
    bool swapped;
    int part;
    double late = 0;  // the share of the episode cut from its start
  };
  std::vector<Item> chosen;
  for (std::size_t e = 0; e < episodes.size(); ++e) {
    const std::size_t g = std::find(groups.begin(), groups.end(), episodes[e].group) - groups.begin();
    for (int r = 0; r < o.rotations; ++r) {
      const int p = o.split == Split::kRandom ? part[e * o.rotations + r] : part[g];
      chosen.push_back({e, r, false, p});
      if (p == 0 && o.swap_anchors) chosen.push_back({e, r, true, p});
      if (p != 0) continue;
      for (double late : o.late_starts) {
        chosen.push_back({e, r, false, p, late});
        if (o.swap_anchors) chosen.push_back({e, r, true, p, late});
      }
    }
  }
  PreparedData out;
  out.preprocessing.signals = o.signals;
  std::vector<Eigen::MatrixXf> raw(chosen.size());
  std::vector<Eigen::MatrixXf> training_rows;
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    const Item& it = chosen[i];
    const double yaw = 2 * kPi * it.rotation / o.rotations;
    Result<Eigen::MatrixXf> x = Features(it.late > 0 ? LateStart(episodes[it.episode].trajectory, it.late)
                                                     : episodes[it.episode].trajectory,
                                         out.preprocessing, yaw, it.swapped);
    if (!x.ok())
      return InvalidArgumentError("protocol: episode '" + episodes[it.episode].group + "': " + x.status().message());
    raw[i] = std::move(x).value();
    if (it.part == 0) training_rows.push_back(raw[i]);
  }
  if (training_rows.empty()) return InvalidArgumentError("protocol: the training part is empty");
  FitNormalisation(training_rows, out.preprocessing);
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    Sequence s{Normalise(raw[i], out.preprocessing), episodes[chosen[i].episode].label};
    (chosen[i].part == 0 ? out.train : chosen[i].part == 1 ? out.validation : out.test).push_back(std::move(s));
  }
  return out;
}

Scores Score(const ActionModel& model, const std::vector<Sequence>& test, int classes) {
  Scores s;
  s.averaged_confusion = Eigen::MatrixXi::Zero(classes, classes);
  std::vector<std::int64_t> bin_right(10, 0), bin_all(10, 0);
  std::int64_t right = 0, averaged_right = 0;
  for (const Sequence& seq : test) {
    ANCHORING_THROW_UNLESS(seq.label >= 0 && seq.label < classes, seq.label, classes);
    const Eigen::MatrixXf p = model.Predict(seq.x);
    ANCHORING_THROW_UNLESS(p.rows() == seq.x.rows() && p.cols() == classes, p.rows(), p.cols(), seq.x.rows());
    const Eigen::Index t = p.rows();
    for (Eigen::Index k = 0; k < t; ++k) {
      Eigen::Index best;
      p.row(k).maxCoeff(&best);
      const bool ok = best == seq.label;
      right += ok;
      const int bin = std::min<int>(9, static_cast<int>(10 * k / t));
      bin_right[bin] += ok;
      ++bin_all[bin];
    }
    s.samples += t;
    Eigen::Index averaged;
    p.colwise().mean().maxCoeff(&averaged);
    ++s.averaged_confusion(seq.label, averaged);
    averaged_right += averaged == seq.label;
    ++s.actions;
  }
  s.per_sample_accuracy = s.samples ? static_cast<double>(right) / s.samples : 0;
  s.averaged_accuracy = s.actions ? static_cast<double>(averaged_right) / s.actions : 0;
  for (int b = 0; b < 10; ++b) s.accuracy_by_percent.push_back(bin_all[b] ? static_cast<double>(bin_right[b]) / bin_all[b] : 0);
  return s;
}

}  // namespace anchoring::learning
