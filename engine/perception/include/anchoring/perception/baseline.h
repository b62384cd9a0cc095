// BaselineSegmenter: the stock-PCL organized segmentation, as PCL's
// organized_segmentation_demo runs it, for the benchmark to compare against.
//
// Full resolution, PCL's demo parameters, no refinement:
//   integral-image normals (max depth change 0.02, smoothing 20; covariance
//   matrix as in the demo, or average 3D gradient as the paper says),
//   OrganizedMultiPlaneSegmentation::segmentAndRefine (10,000 inliers,
//   2 degrees, 2 cm), then OrganizedConnectedComponentSegmentation with
//   EuclideanClusterComparator (1 cm, not depth dependent) over every point
//   that is in no plane, keeping clusters of more than 1,000 points.
// The one change: Debian's PCL 1.13 EuclideanClusterComparator inverts its
// exclude-label test (issue 4, 2026-12-14), so the planes are passed as the
// labels to *keep out* the other way round (see baseline.cc). The table is
// the plane with the most inliers. Nothing else in anchord uses this class.
//
// Not thread-safe: one thread calls Segment().
#ifndef ANCHORING_PERCEPTION_BASELINE_H_
#define ANCHORING_PERCEPTION_BASELINE_H_

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"
#include "anchoring/perception/segmenter.h"

namespace anchoring::perception {

enum class BaselineNormals {
  kCovarianceMatrix,   // PCL's demo
  kAverage3dGradient,  // the paper (Holzer et al. 2012)
};

struct BaselineOptions {
  BaselineNormals normals = BaselineNormals::kCovarianceMatrix;
};

class BaselineSegmenter {
 public:
  explicit BaselineSegmenter(BaselineOptions options = {});

  /// Segments one frame into the same Segmentation the Segmenter returns
  /// (StageTimes: normals, plane, clusters; refine_ms stays 0). Errors as
  /// Segmenter::Segment: kInvalidArgument for an unorganized frame, kInternal
  /// when PCL fails; no plane found is OK with no table and no clusters.
  Result<Segmentation> Segment(const Frame& frame);

  const BaselineOptions& options() const { return options_; }

 private:
  BaselineOptions options_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_BASELINE_H_
