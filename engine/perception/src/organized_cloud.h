// Conversions between anchord's Frame and PCL's organized clouds, and between
// label images and clusters. Private to perception: the only file pair that
// the segmenter and the baseline share.
#ifndef ANCHORING_PERCEPTION_SRC_ORGANIZED_CLOUD_H_
#define ANCHORING_PERCEPTION_SRC_ORGANIZED_CLOUD_H_

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"
#include "anchoring/perception/segmenter.h"

namespace anchoring::perception::internal {

/// kInvalidArgument unless the frame is organized with width*height points and
/// colours; the message says what is missing.
Status CheckOrganized(const Frame& frame);

/// Resizes `cloud` to (width / d) x (height / d) and fills it with the point of
/// every d-th pixel of every d-th row, (u, v) = (d i, d j); NaN stays NaN.
/// Reuses the cloud's storage when the size is unchanged.
void Decimate(const Frame& frame, int decimation, pcl::PointCloud<pcl::PointXYZ>& cloud);

/// The whole frame as an organized x y z rgba cloud (for the baseline).
void ToPclCloud(const Frame& frame, pcl::PointCloud<pcl::PointXYZRGBA>& cloud);

/// The plane n·p + d = 0 scaled to |n| = 1 and signed so that the camera (the
/// origin) is on its positive side (d > 0): n·p + d is then a height above it.
/// PCL's OrganizedMultiPlaneSegmentation::segment() means to do this but does
/// not: its viewpoint test (vp - centroid)·(n, d) with vp = 0 and the
/// centroid's w = 1 is -c·n - d = 0 for every plane through the centroid c,
/// so the sign it returns is that of rounding noise (seen on the simulator's
/// frames, issue 4, 2026-12-14).
Eigen::Vector4f FacingCamera(const Eigen::Vector4f& plane);

/// How many finite points of `cloud` lie within `distance` of the plane.
int CountNear(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4f& plane, float distance);

/// The least-squares plane (through the centroid, normal = the covariance's
/// smallest eigenvector) of the points within `distance` of `plane`, signed to
/// face the camera; `plane` itself when fewer than three points are near it.
Eigen::Vector4f RefitPlane(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4f& plane, float distance);

/// Fills segmentation.clusters and .labels from per-pixel cluster ids (0 =
/// none, any other value = one cluster; ids need not be consecutive but are
/// used as indices, so keep them below the pixel count): clusters
/// are renumbered largest first (ties by first pixel), pixel indices ascending.
void SetClustersFromLabels(const std::vector<std::uint32_t>& ids, Segmentation& segmentation);

/// The same from pixel lists, groups[id] ascending (groups[0] and empty groups
/// are ignored); the lists are moved out.
void SetClustersFromGroups(std::vector<std::vector<int>>& groups, std::size_t pixel_count, Segmentation& segmentation);

}  // namespace anchoring::perception::internal

#endif  // ANCHORING_PERCEPTION_SRC_ORGANIZED_CLOUD_H_
