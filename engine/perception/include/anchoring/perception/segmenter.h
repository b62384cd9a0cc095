// Segmenter: finds the table and the objects standing on it in one organized
// RGB-D frame, the first step of perception (paper §3.1, Figure 2).
//
// The chain follows the paper, which follows Trevor et al. (2013), "Efficient
// organized point cloud segmentation with connected components":
//   1. normals   integral-image normals from the average 3D gradient
//                (Holzer et al. 2012), on the organized cloud decimated by
//                `decimation` (every d-th pixel of every d-th row), computed
//                only where they are used: on the plane search's samples and
//                on the clusters' samples;
//   2. plane     organized multi-plane segmentation (Trevor et al. §III-B) on
//                every plane_subsample-th sample; of the planes it proposes,
//                the one with the most decimated points near it is the table,
//                refitted to those points by least squares;
//   3. clusters  organized connected components (Trevor et al. §III-A) of the
//                points between min_ and max_height_above_table_m, linked when
//                two neighbours are closer than a Euclidean threshold (§III-D);
//   4. refine    splits each cluster where touching or stacked objects meet:
//                at concave creases (the convexity test of LCCP, Stein et al.
//                2014, eq. 3), at depth steps, and at colour edges that lie
//                along a change of surface normal; joins handles and cup rims
//                cut off by missing depth (see refiner.h);
//   then each decimated label is carried back to the full-resolution pixels
//   it stands for, pixel by pixel, so that clusters hold full-resolution
//   pixel indices.
//
// On a 640x480 frame at the default options the chain takes about 9 ms on a
// 2-core machine; decimation = 1 runs it at full resolution, about 4x slower.
//
// Inputs:  an organized Frame (points and colours, width x height).
// Outputs: the table plane and the object clusters, as full-resolution pixel
//          indices and a label image, with the time each stage took.
// State:   scratch buffers (decimated cloud, normals, labels) reused from one
//          frame to the next, so that a steady stream allocates nothing.
// Not thread-safe: one thread calls Segment(). Distinct Segmenters share
// nothing and may run concurrently.
#ifndef ANCHORING_PERCEPTION_SEGMENTER_H_
#define ANCHORING_PERCEPTION_SEGMENTER_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"

namespace anchoring::perception {

/// Every parameter of the segmentation chain. Lengths are in metres, angles in
/// degrees, counts in full-resolution points unless a field says otherwise.
/// The defaults were measured on the real clouds in ../shared/data (a stereo
/// mug scene, a Kinect carpet scene and four mOSD tabletop scenes) and on the
/// simulator; see segmenter.cc for what each one protects against.
struct SegmenterOptions {
  /// 1 = full resolution; d = every d-th pixel of every d-th row (2 turns
  /// 640x480 into 320x240). Labels are always returned at full resolution.
  int decimation = 2;

  /// Integral-image normals: PCL's max depth change factor. Neighbours whose
  /// depths differ by more than 2 * factor * (depth + 1 m) mark a depth edge,
  /// which the smoothing does not cross (0.02: 8 cm at 1 m, in PCL 1.13).
  float normal_max_depth_change = 0.02f;
  /// Integral-image normals: the smoothing window, in full-resolution pixels
  /// (divided by `decimation` on the decimated cloud); PCL scales it with depth.
  float normal_smoothing = 20.0f;

  /// Plane: the least number of inliers a plane needs, at full resolution
  /// (divided by (decimation * plane_subsample)^2 where it is searched).
  int min_plane_inliers = 10000;
  /// Plane: the search runs on every k-th sample of every k-th row of the
  /// normals' grid (2: on 160x120 at the default decimation). The table is
  /// large, so it is found the same for a quarter of the cost; 1 searches the
  /// normals' grid itself.
  int plane_subsample = 2;
  /// Plane: neighbouring normals within this angle belong to the same plane.
  float plane_angular_threshold_deg = 2.0f;
  /// Plane: neighbours whose plane offsets differ by less than this (at 1 m;
  /// PCL scales it with depth squared) belong to the same plane.
  float plane_distance_threshold_m = 0.02f;

  /// Clusters: two neighbouring full-resolution pixels are linked when their
  /// points are closer than this. On the decimated grid neighbours are
  /// `decimation` pixels apart, so the threshold is multiplied by decimation.
  float cluster_distance_threshold_m = 0.01f;
  /// Clusters: a cluster with fewer points than this is dropped. PCL's demo
  /// keeps clusters over 1,000; the simulator's small objects (a lemon, a
  /// knife, an orange at 1.1 m) show only 500-900 pixels.
  int min_cluster_points = 400;
  /// What counts as "on the table": points whose height above the table plane
  /// lies in [min, max]. min clears the table's own noise: the cut is this
  /// floor or three times the depth noise at the point's range, whichever is
  /// more (7.3 mm at 1.2 m, 18 mm at 2 m; segmenter.cc); max drops walls,
  /// people and shelves behind it.
  float min_height_above_table_m = 0.007f;
  float max_height_above_table_m = 0.5f;

  /// Refinement: split clusters where touching or stacked objects meet.
  bool refine = true;
  /// Refinement: a pixel is tested for a concave crease between the samples
  /// this many full-resolution pixels before and after it along its row and
  /// its column (the normals are smoothed over several pixels, so adjacent
  /// samples see only a fraction of a crease's angle). Divided by decimation.
  int crease_step_px = 4;
  /// Refinement: surfaces meeting at a concave angle larger than this (0 =
  /// flat; LCCP's convexity test) make an edge.
  float crease_angle_deg = 20.0f;
  /// Refinement: a depth step between neighbours larger than this times the
  /// depth (and more than twice the slope on either side) is an edge
  /// (0.01 = 1 cm at 1 m).
  float depth_step_factor = 0.01f;
  /// Refinement: a concave turn weaker than crease_angle_deg but larger than
  /// colour_edge_normal_angle_deg is an edge too when the colours on its two
  /// sides differ by more than this (Euclidean distance of the chromaticities
  /// r,g,b / (r+g+b), 0..1.41).
  float colour_edge_threshold = 0.12f;
  float colour_edge_normal_angle_deg = 10.0f;
  /// Refinement: an edge is a line; 8-connected runs of edge pixels shorter
  /// than this many full-resolution pixels (divided by decimation) are noise,
  /// not evidence that two pieces are separate objects.
  int min_edge_pixels = 16;
  /// Refinement: markers for the flood are the parts of a cluster at least this
  /// many full-resolution pixels (divided by decimation) away from any edge, so
  /// an edge line with a gap narrower than twice this still separates them.
  int core_margin_px = 4;
  /// Refinement: two adjacent pieces are merged again unless at least this
  /// fraction of their shared border lies on an edge.
  float border_edge_fraction = 0.75f;
  /// Refinement: a cluster that comes within part_gap_m of another, does not
  /// reach down to the table (its lowest point is higher than
  /// part_min_clearance_m) and does not rest on the other either is a part of
  /// it (a handle cut off by a gap in the depth) and joins it.
  float part_gap_m = 0.03f;
  float part_min_clearance_m = 0.03f;
  /// Refinement: pieces smaller than this (full-resolution points) are merged
  /// back into the neighbour they share the longest border with.
  int min_piece_points = 1500;
  /// Refinement: two flat pieces of at least side_by_side_points
  /// (full-resolution points) each, lying on the table (their lowest points
  /// within standing_height_m of it, their mean height under flat_height_m),
  /// that share a border shorter than side_by_side_border times the shorter
  /// of their outlines and whose bright points' mean chromaticities differ
  /// by more than colour_edge_threshold are two objects side by side,
  /// touching at a point (a knife's tip against a cutting board; not a
  /// spoon's bowl and handle, of one colour): neither of the two rules above
  /// merges them (the attached-part rule, part_gap_m, still may). Not taller pieces, such as the fist that takes
  /// a knife from the table: the tracker follows the two as one while the
  /// hand holds it. side_by_side_border 0 turns this off.
  float side_by_side_border = 0.1f;
  float standing_height_m = 0.012f;
  float flat_height_m = 0.025f;
  int side_by_side_points = 500;
};

/// The supporting plane: n·p + d = 0 with |n| = 1 and n pointing to the camera,
/// so n·p + d is a point's height above the table.
struct Plane {
  Eigen::Vector4f coefficients = Eigen::Vector4f::Zero();
  int inliers = 0;  // full-resolution points (decimated inliers times decimation^2)
};

/// Milliseconds each stage took. normals_ms includes building the decimated
/// cloud and the clusters' normals for refinement; refine_ms includes carrying
/// labels back to full resolution (or clusters_ms does, when refinement is off). Segment() leaves describe_ms at
/// 0; whoever calls Describe() records it there.
struct StageTimes {
  double normals_ms = 0, plane_ms = 0, clusters_ms = 0, refine_ms = 0, describe_ms = 0;
  double total_ms() const { return normals_ms + plane_ms + clusters_ms + refine_ms + describe_ms; }
};

struct Segmentation {
  int width = 0, height = 0;  // of the frame (full resolution)
  /// The table; empty when no plane was found (and then there are no clusters).
  std::optional<Plane> table;
  /// Full-resolution pixel indices (v * width + u) of each object, ascending,
  /// largest cluster first.
  std::vector<std::vector<int>> clusters;
  /// Per full-resolution pixel: 0 = not an object, k = clusters[k - 1].
  std::vector<std::uint16_t> labels;
  StageTimes times;
};

/// Whether a camera-frame point lies where the segmenter takes points for
/// objects: above the table `plane` (n·p + d, n up) by at least
/// min_height_above_table_m, or three times the sensor's depth noise at its
/// depth when that is more (Nguyen, Izadi and Lovell 2012), so that a far,
/// noisy table is not an object; and at most max_height_above_table_m.
/// False for a NaN point.
bool InObjectBand(const SegmenterOptions& options, const Eigen::Vector4f& plane, const Eigen::Vector3f& p);

class Segmenter {
 public:
  /// Throws ProgrammerError naming the value when an option is out of range
  /// (decimation < 1, non-positive thresholds, min > max height).
  explicit Segmenter(SegmenterOptions options);
  ~Segmenter();
  Segmenter(Segmenter&&) noexcept;
  Segmenter& operator=(Segmenter&&) noexcept;

  /// Segments one frame. Returns kInvalidArgument when the frame is not
  /// organized (no pixels, or points/colours not width x height), kInternal
  /// when PCL or OpenCV fails. Finding no plane is not an error: the result is
  /// OK with `table` empty and no clusters.
  Result<Segmentation> Segment(const Frame& frame);

  const SegmenterOptions& options() const { return options_; }

 private:
  struct Scratch;
  Result<Segmentation> SegmentOrganized(const Frame& frame);
  // Runs the plane search on the scratch's subsampled grid or on the normals'
  // grid; the index of the plane with the most inliers in the scratch's plane
  // lists, or their size when there is none.
  std::size_t FindTable(bool subsampled, int min_inliers);

  SegmenterOptions options_;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_SEGMENTER_H_
