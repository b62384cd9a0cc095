// BaselineTrackerPool: the stock PCL tracker, one per object, exactly as PCL's
// tracking tutorial sets it up (KLD-adaptive particle filter, OpenMP, 400
// particles, XYZRPY particles, approximate-nearest-pair coherence over an
// octree with distance and HSV colour terms, reference and input clouds
// down-sampled on a 2 mm grid). It exists only so that `anchord bench
// perception` can measure TrackerPool against it in the same run; the daemon
// never uses it.
// Not thread-safe (PCL's tracker uses OpenMP threads internally).
#ifndef ANCHORING_PERCEPTION_BASELINE_TRACKER_H_
#define ANCHORING_PERCEPTION_BASELINE_TRACKER_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "anchoring/core/frame.h"

namespace anchoring::perception {

class BaselineTrackerPool {
 public:
  /// `particles` per tracker (the tutorial's setParticleNum / setMaximumParticleNum).
  explicit BaselineTrackerPool(int particles = 400, int threads = 2);
  ~BaselineTrackerPool();

  /// Starts tracking a cluster of `frame` (full-resolution pixel indices).
  void Seed(const Frame& frame, const std::vector<int>& cluster_pixels);
  /// Runs every tracker once on `frame`.
  void Update(const Frame& frame);
  /// Each tracker's estimated centroid, in seeding order.
  std::vector<Eigen::Vector3f> positions() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_BASELINE_TRACKER_H_
