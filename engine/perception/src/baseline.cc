#include "anchoring/perception/baseline.h"

#include <pcl/exceptions.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include <chrono>
#include <cmath>
#include <set>

#include "organized_cloud.h"

namespace anchoring::perception {

namespace {

using PointT = pcl::PointXYZRGBA;  // the demo's point type
using Cloud = pcl::PointCloud<PointT>;

// PCL's organized_segmentation_demo (apps/src/organized_segmentation_demo.cpp).
constexpr float kMaxDepthChangeFactor = 0.02f;
constexpr float kNormalSmoothingSize = 20.0f;
constexpr unsigned kMinPlaneInliers = 10000;
constexpr double kAngularThresholdRad = 2.0 * M_PI / 180.0;  // the demo has said 2 and 3 degrees over the years
constexpr double kPlaneDistanceThresholdM = 0.02;
constexpr float kClusterDistanceThresholdM = 0.01f;
constexpr std::size_t kMinClusterPoints = 1000;  // the demo keeps clusters with more than this

// Labels of the relabelled cloud handed to the Euclidean comparator.
constexpr std::uint32_t kNotInPlane = 0;
constexpr std::uint32_t kInPlane = 1;

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

BaselineSegmenter::BaselineSegmenter(BaselineOptions options) : options_(options) {}

Result<Segmentation> BaselineSegmenter::Segment(const Frame& frame) {
  ANCHORING_RETURN_IF_ERROR(internal::CheckOrganized(frame));
  using Clock = std::chrono::steady_clock;
  try {
    Segmentation out;
    out.width = frame.width;
    out.height = frame.height;
    Cloud::Ptr cloud(new Cloud);
    internal::ToPclCloud(frame, *cloud);

    auto start = Clock::now();
    pcl::IntegralImageNormalEstimation<PointT, pcl::Normal> ne;
    ne.setNormalEstimationMethod(options_.normals == BaselineNormals::kCovarianceMatrix ? ne.COVARIANCE_MATRIX
                                                                                       : ne.AVERAGE_3D_GRADIENT);
    ne.setMaxDepthChangeFactor(kMaxDepthChangeFactor);
    ne.setNormalSmoothingSize(kNormalSmoothingSize);
    pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
    ne.setInputCloud(cloud);
    ne.compute(*normals);
    out.times.normals_ms = MillisecondsSince(start);

    start = Clock::now();
    pcl::OrganizedMultiPlaneSegmentation<PointT, pcl::Normal, pcl::Label> mps;
    mps.setMinInliers(kMinPlaneInliers);
    mps.setAngularThreshold(kAngularThresholdRad);
    mps.setDistanceThreshold(kPlaneDistanceThresholdM);
    mps.setInputNormals(normals);
    mps.setInputCloud(cloud);
    std::vector<pcl::PlanarRegion<PointT>, Eigen::aligned_allocator<pcl::PlanarRegion<PointT>>> regions;
    std::vector<pcl::ModelCoefficients> coefficients;
    std::vector<pcl::PointIndices> inliers, label_indices, boundary_indices;
    pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
    mps.segmentAndRefine(regions, coefficients, inliers, labels, label_indices, boundary_indices);
    out.times.plane_ms = MillisecondsSince(start);
    if (regions.empty()) {  // the demo clusters nothing without a plane
      out.labels.assign(frame.pixel_count(), 0);
      return out;
    }
    std::size_t table = 0;
    for (std::size_t i = 1; i < inliers.size(); ++i)
      if (inliers[i].indices.size() > inliers[table].indices.size()) table = i;
    out.table = Plane{internal::FacingCamera(Eigen::Vector4f(coefficients[table].values[0], coefficients[table].values[1],
                                                             coefficients[table].values[2], coefficients[table].values[3])),
                      static_cast<int>(inliers[table].indices.size())};

    start = Clock::now();
    // The demo excludes every label with more than min-inliers points.
    std::set<std::uint32_t> plane_labels;
    for (std::size_t i = 0; i < label_indices.size(); ++i)
      if (label_indices[i].indices.size() > kMinPlaneInliers) plane_labels.insert(static_cast<std::uint32_t>(i));
    // Workaround, issue 4, 2026-12-14: Debian's PCL 1.13
    // EuclideanClusterComparator::compare() returns false when a label is NOT
    // in the exclude set, so given the plane labels (as the demo does) it links
    // only plane points. Relabel instead: plane points kInPlane, all others
    // kNotInPlane, and pass {kNotInPlane} as the "exclude" set, which this
    // comparator then treats as the set to cluster. segmenter_test.cc pins it.
    pcl::PointCloud<pcl::Label>::Ptr relabelled(new pcl::PointCloud<pcl::Label>);
    relabelled->resize(labels->width, labels->height);
    for (std::size_t i = 0; i < labels->size(); ++i)
      (*relabelled)[i].label = plane_labels.count((*labels)[i].label) ? kInPlane : kNotInPlane;
    auto keep = std::make_shared<std::set<std::uint32_t>>(std::set<std::uint32_t>{kNotInPlane});
    pcl::EuclideanClusterComparator<PointT, pcl::Label>::Ptr comparator(
        new pcl::EuclideanClusterComparator<PointT, pcl::Label>);
    comparator->setInputCloud(cloud);
    comparator->setLabels(relabelled);
    comparator->setExcludeLabels(keep);
    comparator->setDistanceThreshold(kClusterDistanceThresholdM, false);
    pcl::PointCloud<pcl::Label> cluster_labels;
    std::vector<pcl::PointIndices> cluster_indices;
    pcl::OrganizedConnectedComponentSegmentation<PointT, pcl::Label> components(comparator);
    components.setInputCloud(cloud);
    components.segment(cluster_labels, cluster_indices);
    std::vector<std::uint32_t> ids(frame.pixel_count(), 0);
    std::uint32_t next = 1;
    for (const pcl::PointIndices& cluster : cluster_indices) {
      // A plane point links to nothing, so it is a cluster of one; the size
      // test drops those with the demo's small clusters.
      if (cluster.indices.size() <= kMinClusterPoints) continue;
      for (int i : cluster.indices) ids[static_cast<std::size_t>(i)] = next;
      ++next;
    }
    internal::SetClustersFromLabels(ids, out);
    out.times.clusters_ms = MillisecondsSince(start);
    return out;
  } catch (const pcl::PCLException& e) {
    return InternalError(std::string("PCL failed in the baseline segmentation: ") + e.what());
  }
}

}  // namespace anchoring::perception
