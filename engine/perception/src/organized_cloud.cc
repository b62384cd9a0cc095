#include "organized_cloud.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace anchoring::perception::internal {

Status CheckOrganized(const Frame& frame) {
  if (!frame.organized())
    return InvalidArgumentError("segmentation needs an organized frame (width x height pixels); this one has " +
                                std::to_string(frame.width) + "x" + std::to_string(frame.height));
  if (frame.points.size() != frame.pixel_count() || frame.colors.size() != frame.pixel_count())
    return InvalidArgumentError("the frame is " + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                                " but has " + std::to_string(frame.points.size()) + " points and " +
                                std::to_string(frame.colors.size()) + " colours");
  return OkStatus();
}

void Decimate(const Frame& frame, int decimation, pcl::PointCloud<pcl::PointXYZ>& cloud) {
  const int d = decimation;
  const int w = frame.width / d, h = frame.height / d;
  if (static_cast<int>(cloud.width) != w || static_cast<int>(cloud.height) != h) cloud.resize(w, h);
  cloud.is_dense = false;
  for (int j = 0; j < h; ++j) {
    const Eigen::Vector3f* row = &frame.points[static_cast<std::size_t>(j) * d * frame.width];
    pcl::PointXYZ* out = &cloud[static_cast<std::size_t>(j) * w];
    for (int i = 0; i < w; ++i) {
      const Eigen::Vector3f& p = row[i * d];
      out[i].x = p.x();
      out[i].y = p.y();
      out[i].z = p.z();
    }
  }
}

void ToPclCloud(const Frame& frame, pcl::PointCloud<pcl::PointXYZRGBA>& cloud) {
  cloud.resize(frame.width, frame.height);
  cloud.is_dense = false;
  for (std::size_t i = 0; i < frame.pixel_count(); ++i) {
    pcl::PointXYZRGBA& q = cloud[i];
    q.x = frame.points[i].x();
    q.y = frame.points[i].y();
    q.z = frame.points[i].z();
    q.r = frame.colors[i].r;
    q.g = frame.colors[i].g;
    q.b = frame.colors[i].b;
    q.a = 255;
  }
}

Eigen::Vector4f FacingCamera(const Eigen::Vector4f& plane) {
  const float norm = plane.head<3>().norm();
  ANCHORING_THROW_UNLESS(norm > 0, plane.transpose());
  return (plane[3] < 0 ? -plane : plane) / norm;
}

int CountNear(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4f& plane, float distance) {
  int n = 0;
  for (const pcl::PointXYZ& p : cloud) n += std::abs(plane.head<3>().dot(p.getVector3fMap()) + plane[3]) < distance;
  return n;  // NaN compares false
}

Eigen::Vector4f RefitPlane(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Vector4f& plane, float distance) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  int n = 0;
  for (const pcl::PointXYZ& p : cloud) {
    if (!(std::abs(plane.head<3>().dot(p.getVector3fMap()) + plane[3]) < distance)) continue;
    const Eigen::Vector3d q = p.getVector3fMap().cast<double>();
    sum += q;
    outer += q * q.transpose();
    ++n;
  }
  if (n < 3) return plane;
  const Eigen::Vector3d centroid = sum / n;
  const Eigen::Matrix3d covariance = outer / n - centroid * centroid.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
  Eigen::Vector3d normal = eigen.eigenvectors().col(0);  // smallest eigenvalue first
  if (normal.dot(plane.head<3>().cast<double>()) < 0) normal = -normal;
  return FacingCamera(Eigen::Vector4f(normal.x(), normal.y(), normal.z(), -normal.dot(centroid)));
}

void SetClustersFromLabels(const std::vector<std::uint32_t>& ids, Segmentation& segmentation) {
  std::uint32_t max_id = 0;
  for (std::uint32_t id : ids) max_id = std::max(max_id, id);
  std::vector<std::vector<int>> groups(static_cast<std::size_t>(max_id) + 1);
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] != 0) groups[ids[i]].push_back(static_cast<int>(i));
  SetClustersFromGroups(groups, ids.size(), segmentation);
}

void SetClustersFromGroups(std::vector<std::vector<int>>& groups, std::size_t pixel_count, Segmentation& segmentation) {
  std::vector<std::size_t> order;
  for (std::size_t g = 1; g < groups.size(); ++g)
    if (!groups[g].empty()) order.push_back(g);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (groups[a].size() != groups[b].size()) return groups[a].size() > groups[b].size();
    return groups[a].front() < groups[b].front();
  });
  segmentation.clusters.clear();
  segmentation.labels.assign(pixel_count, 0);
  for (std::size_t k = 0; k < order.size() && k < std::numeric_limits<std::uint16_t>::max(); ++k) {
    for (int i : groups[order[k]]) segmentation.labels[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(k + 1);
    segmentation.clusters.push_back(std::move(groups[order[k]]));
  }
}

}  // namespace anchoring::perception::internal
