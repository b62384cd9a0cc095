// Description: what perception measures about each segmented cluster (paper
// §3.1, after segmentation): its point count, its position attribute (the
// centroid), a 3D bounding box oriented to the table, that box's projection
// into the image, and, for the classifier, an image crop and a colour
// histogram.
//
// The table frame. Boxes are expressed in a frame whose z axis is the table
// normal n (pointing to the camera, i.e. up) and whose x axis is the camera's
// x axis projected on the table plane (or the camera's z axis projected, if
// the camera looks straight along x). A box's yaw turns its long side about
// n, starting from that x axis, counter-clockwise seen from above.
//
// Pure functions of their inputs; thread-safe.
#ifndef ANCHORING_PERCEPTION_DESCRIPTION_H_
#define ANCHORING_PERCEPTION_DESCRIPTION_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"
#include "anchoring/perception/segmenter.h"

namespace anchoring::perception {

/// The colour histogram: hue x saturation x value in HSV (hue in 8 bins of
/// 45 degrees, saturation and value in 4 bins of 0.25 each), bin
/// (h * kSaturationBins + s) * kValueBins + v, normalised to sum 1 over the
/// cluster's pixels (all zero for an empty cluster).
constexpr int kHueBins = 8;
constexpr int kSaturationBins = 4;
constexpr int kValueBins = 4;
constexpr int kHistogramBins = kHueBins * kSaturationBins * kValueBins;

/// What the classifier sees of one cluster.
struct ClusterAppearance {
  ImageBox crop_box;               // where the crop lies in the frame (the percept's image_box)
  int width = 0, height = 0;       // of the crop, = crop_box's
  std::vector<Rgb8> crop;          // width * height, row-major: the frame's pixels inside crop_box
  std::vector<std::uint8_t> mask;  // width * height: 1 where the pixel belongs to the cluster
  std::vector<float> histogram;    // kHistogramBins, over the cluster's pixels (see above)
};

/// The table frame of the header comment: origin on the plane (the foot of the
/// camera's perpendicular), axes x, y in the plane, z = the normal.
struct TableFrame {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f x_axis = Eigen::Vector3f::UnitX();
  Eigen::Vector3f y_axis = Eigen::Vector3f::UnitY();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();

  /// From plane coefficients n·p + d = 0 (n need not be unit length). When
  /// there is no table, `TableFrame::FromPlane({0, -1, 0, 0})`: up is the
  /// camera's -y.
  static TableFrame FromPlane(const Eigen::Vector4f& coefficients);
};

/// A cluster's lowest point within this of the table plane means it rests
/// on the table, and its box reaches down to the table.
constexpr float kRestingOnTableM = 0.03f;

/// One Percept per cluster of `segmentation`, in the same order (index i is
/// clusters[i]): point_count, position = centroid (camera frame), box = the
/// smallest rectangle of the points projected on the table (long side first
/// in extents, yaw of the long side in [-pi/2, pi/2)) times the height from the
/// table (from 0 when the cluster's lowest point is within
/// kRestingOnTableM of the table, else from that point) to its highest point,
/// image_box = that box's eight corners projected through the frame's
/// intrinsics, clipped to the image (empty when all lie behind the camera).
/// categories are left empty (the classifier fills them).
/// Without a table (segmentation.table empty) the camera's -y is up.
std::vector<Percept> Describe(const Frame& frame, const Segmentation& segmentation);

/// The crop of `box` (clipped to the frame), the cluster's mask in it and the
/// cluster's colour histogram. `cluster` holds full-resolution pixel indices.
ClusterAppearance DescribeAppearance(const Frame& frame, const std::vector<int>& cluster, const ImageBox& box);

/// DescribeAppearance for every percept of Describe(): percepts[i] is cluster i.
std::vector<ClusterAppearance> DescribeAppearances(const Frame& frame, const Segmentation& segmentation,
                                                   const std::vector<Percept>& percepts);

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_DESCRIPTION_H_
