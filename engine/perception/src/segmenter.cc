#include "anchoring/perception/segmenter.h"

#include <pcl/exceptions.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <opencv2/core.hpp>

#include "organized_cloud.h"
#include "refiner.h"

namespace anchoring::perception {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Normals = pcl::PointCloud<pcl::Normal>;
using Labels = pcl::PointCloud<pcl::Label>;

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
// A Kinect depth edge is smeared over about two pixels, so depth steps are
// measured across two full-resolution pixels.
constexpr int kDepthStepSpanPx = 2;
// Euclidean clusters smaller than this (full-resolution points) are noise,
// not even a handle.
constexpr int kMinPartPoints = 100;
// How far (full-resolution pixels) around each pixel a part's object is sought.
constexpr int kPartWindowPx = 4;

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

float Height(const Eigen::Vector4f& plane, const Eigen::Vector3f& p) { return plane.head<3>().dot(p) + plane[3]; }

}  // namespace

// Nguyen, Izadi and Lovell 2012: sigma_z = 1.2 mm + 1.9 mm (z - 0.4 m)^2 for a
// Kinect-class sensor; three of them are 7.3 mm at 1.2 m, 18 mm at 2 m.
bool InObjectBand(const SegmenterOptions& o, const Eigen::Vector4f& plane, const Eigen::Vector3f& p) {
  const float dz = p.z() - 0.4f;
  const float h = Height(plane, p);
  return h >= std::max(o.min_height_above_table_m, 3.0f * (0.0012f + 0.0019f * dz * dz)) &&
         h <= o.max_height_above_table_m;
}

// Buffers kept from one frame to the next. PCL's stages take shared pointers,
// so the clouds live in shared_ptrs that never leave this struct.
struct Segmenter::Scratch {
  Cloud::Ptr cloud{new Cloud};           // decimated points
  Cloud::Ptr candidates{new Cloud};      // decimated points on the table; NaN elsewhere
  Normals::Ptr normals{new Normals};
  Cloud::Ptr plane_cloud{new Cloud};     // every plane_subsample-th decimated point, for the plane search
  Normals::Ptr plane_normals{new Normals};
  Normals sparse_normals;                // normals at the indices below, in their order
  pcl::IndicesPtr plane_indices{new pcl::Indices}, cluster_indices{new pcl::Indices};
  Labels::Ptr plane_labels{new Labels};
  Labels cluster_labels;
  std::vector<pcl::PointIndices> plane_label_indices, cluster_label_indices;
  std::vector<pcl::ModelCoefficients> plane_coefficients;
  std::vector<pcl::PointIndices> plane_inliers;
  std::vector<Eigen::Vector4f, Eigen::aligned_allocator<Eigen::Vector4f>> plane_centroids;
  std::vector<Eigen::Matrix3f, Eigen::aligned_allocator<Eigen::Matrix3f>> plane_covariances;
  std::vector<Rgb8> colours;             // decimated colours
  std::vector<std::uint32_t> grid_ids;   // per decimated pixel: 0 none, k cluster
  std::vector<std::uint32_t> euclidean_ids;  // grid_ids before refinement
  std::vector<int> row_first, row_last;  // per decimated row: first and last labelled column
  std::vector<std::vector<int>> groups;  // per id: full-resolution pixels
  std::vector<int> counts;               // per id: pixels
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> normal_estimation;
  pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> plane_segmentation;
  pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label>::Ptr comparator{
      new pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label>};
  internal::RefinerScratch refiner;
};

Segmenter::Segmenter(SegmenterOptions options) : options_(options), scratch_(std::make_unique<Scratch>()) {
  const SegmenterOptions& o = options_;
  ANCHORING_THROW_UNLESS(o.decimation >= 1 && o.decimation <= 8, o.decimation);
  ANCHORING_THROW_UNLESS(o.plane_subsample >= 1 && o.plane_subsample <= 8, o.plane_subsample);
  ANCHORING_THROW_UNLESS(o.normal_max_depth_change > 0, o.normal_max_depth_change);
  ANCHORING_THROW_UNLESS(o.normal_smoothing >= 1, o.normal_smoothing);
  ANCHORING_THROW_UNLESS(o.min_plane_inliers >= 3, o.min_plane_inliers);
  ANCHORING_THROW_UNLESS(o.plane_angular_threshold_deg > 0 && o.plane_angular_threshold_deg < 90,
                         o.plane_angular_threshold_deg);
  ANCHORING_THROW_UNLESS(o.plane_distance_threshold_m > 0, o.plane_distance_threshold_m);
  ANCHORING_THROW_UNLESS(o.cluster_distance_threshold_m > 0, o.cluster_distance_threshold_m);
  ANCHORING_THROW_UNLESS(o.min_cluster_points >= 1, o.min_cluster_points);
  ANCHORING_THROW_UNLESS(o.min_height_above_table_m < o.max_height_above_table_m, o.min_height_above_table_m,
                         o.max_height_above_table_m);
  ANCHORING_THROW_UNLESS(o.crease_step_px >= 1, o.crease_step_px);
  ANCHORING_THROW_UNLESS(o.crease_angle_deg > 0 && o.crease_angle_deg < 180, o.crease_angle_deg);
  ANCHORING_THROW_UNLESS(o.depth_step_factor > 0, o.depth_step_factor);
  ANCHORING_THROW_UNLESS(o.colour_edge_threshold > 0, o.colour_edge_threshold);
  ANCHORING_THROW_UNLESS(o.min_piece_points >= 1, o.min_piece_points);
  ANCHORING_THROW_UNLESS(o.core_margin_px >= 0, o.core_margin_px);
  ANCHORING_THROW_UNLESS(o.min_edge_pixels >= 1, o.min_edge_pixels);
  ANCHORING_THROW_UNLESS(o.part_gap_m >= 0, o.part_gap_m);
  ANCHORING_THROW_UNLESS(o.border_edge_fraction >= 0 && o.border_edge_fraction <= 1, o.border_edge_fraction);
  ANCHORING_THROW_UNLESS(o.side_by_side_border >= 0 && o.side_by_side_border <= 1, o.side_by_side_border);
  ANCHORING_THROW_UNLESS(o.side_by_side_border == 0 || (o.standing_height_m >= 0 && o.standing_height_m < o.flat_height_m),
                         o.standing_height_m, o.flat_height_m);
  ANCHORING_THROW_UNLESS(o.side_by_side_points >= 1, o.side_by_side_points);

  Scratch& s = *scratch_;
  const float d = static_cast<float>(o.decimation);
  s.normal_estimation.setNormalEstimationMethod(s.normal_estimation.AVERAGE_3D_GRADIENT);
  s.normal_estimation.setMaxDepthChangeFactor(o.normal_max_depth_change);
  s.normal_estimation.setNormalSmoothingSize(std::max(1.0f, o.normal_smoothing / d));
  s.plane_segmentation.setAngularThreshold(o.plane_angular_threshold_deg * static_cast<float>(M_PI) / 180.0f);
  s.plane_segmentation.setDistanceThreshold(o.plane_distance_threshold_m);
  s.comparator->setDistanceThreshold(o.cluster_distance_threshold_m * d, false);
}

Segmenter::~Segmenter() = default;
Segmenter::Segmenter(Segmenter&&) noexcept = default;
Segmenter& Segmenter::operator=(Segmenter&&) noexcept = default;

Result<Segmentation> Segmenter::Segment(const Frame& frame) {
  ANCHORING_RETURN_IF_ERROR(internal::CheckOrganized(frame));
  if (frame.width < 3 * options_.decimation || frame.height < 3 * options_.decimation)
    return InvalidArgumentError("the frame (" + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                                ") is too small for decimation " + std::to_string(options_.decimation));
  try {
    return SegmentOrganized(frame);
  } catch (const pcl::PCLException& e) {
    return InternalError(std::string("PCL failed in segmentation: ") + e.what());
  } catch (const cv::Exception& e) {
    return InternalError(std::string("OpenCV failed in segmentation: ") + e.what());
  }
}

std::size_t Segmenter::FindTable(bool subsampled, int min_inliers) {
  Scratch& s = *scratch_;
  s.plane_coefficients.clear();
  s.plane_inliers.clear();
  s.plane_centroids.clear();
  s.plane_covariances.clear();
  s.plane_label_indices.clear();
  // OrganizedConnectedComponentSegmentation resize()s the label cloud and then
  // trusts every label to start invalid; stale labels from the previous frame
  // send it out of bounds. So the reused label clouds are emptied first.
  s.plane_labels->clear();
  s.plane_segmentation.setMinInliers(static_cast<unsigned>(min_inliers));
  s.plane_segmentation.setInputNormals(subsampled ? s.plane_normals : s.normals);
  s.plane_segmentation.setInputCloud(subsampled ? s.plane_cloud : s.cloud);
  s.plane_segmentation.segment(s.plane_coefficients, s.plane_inliers, s.plane_centroids, s.plane_covariances,
                               *s.plane_labels, s.plane_label_indices);
  std::size_t best = s.plane_inliers.size();
  for (std::size_t i = 0; i < s.plane_inliers.size(); ++i)
    if (best == s.plane_inliers.size() || s.plane_inliers[i].indices.size() > s.plane_inliers[best].indices.size())
      best = i;
  return best;
}

Result<Segmentation> Segmenter::SegmentOrganized(const Frame& frame) {
  using Clock = std::chrono::steady_clock;
  Scratch& s = *scratch_;
  const SegmenterOptions& o = options_;
  const int d = o.decimation;
  Segmentation out;
  out.width = frame.width;
  out.height = frame.height;

  // 1. Normals on the decimated cloud. The integral images cover the whole
  // grid (setInputCloud builds them), but normals are computed only where
  // they are used: on the plane search's samples now, and on the clusters'
  // samples once there are clusters (refinement); per-point normals are most
  // of this stage's cost.
  auto start = Clock::now();
  internal::Decimate(frame, d, *s.cloud);
  const int gw = static_cast<int>(s.cloud->width), gh = static_cast<int>(s.cloud->height);
  const std::size_t grid_size = static_cast<std::size_t>(gw) * gh;
  s.normal_estimation.setInputCloud(s.cloud);
  const int k = o.plane_subsample;
  const int pw = gw / k, ph = gh / k;
  if (k > 1) {
    s.plane_indices->clear();
    for (int j = 0; j < ph; ++j)
      for (int i = 0; i < pw; ++i) s.plane_indices->push_back(j * k * gw + i * k);
    s.normal_estimation.setIndices(s.plane_indices);
    s.normal_estimation.compute(s.sparse_normals);
    if (static_cast<int>(s.plane_cloud->width) != pw || static_cast<int>(s.plane_cloud->height) != ph) {
      s.plane_cloud->resize(static_cast<pcl::uindex_t>(pw), static_cast<pcl::uindex_t>(ph));
      s.plane_normals->resize(static_cast<pcl::uindex_t>(pw), static_cast<pcl::uindex_t>(ph));
    }
    s.plane_cloud->is_dense = false;
    s.plane_normals->is_dense = false;
    for (std::size_t n = 0; n < s.plane_indices->size(); ++n) {
      (*s.plane_cloud)[n] = (*s.cloud)[static_cast<std::size_t>((*s.plane_indices)[n])];
      (*s.plane_normals)[n] = s.sparse_normals[n];
    }
  } else {
    s.normal_estimation.setIndices(pcl::IndicesPtr());  // none: every point
    s.normal_estimation.compute(*s.normals);
  }
  out.times.normals_ms = MillisecondsSince(start);

  // 2. The table: of the planes found, the one with the most points near it.
  start = Clock::now();
  // The table is large: searching for it on every plane_subsample-th sample
  // of the normals' grid finds the same plane for a fraction of the cost.
  std::size_t best = FindTable(k > 1, std::max(3, o.min_plane_inliers / (d * k * d * k)));
  int plane_step = k;  // grid step of the plane search that found the table
  if (best == s.plane_inliers.size() && k > 1) {
    // A noisy table (the stereo mug scene) can fall apart into pieces on the
    // sparser grid: search the normals' grid itself before giving up.
    out.times.plane_ms = MillisecondsSince(start);
    start = Clock::now();
    s.normal_estimation.setIndices(pcl::IndicesPtr());
    s.normal_estimation.compute(*s.normals);
    out.times.normals_ms += MillisecondsSince(start);
    start = Clock::now();
    best = FindTable(false, std::max(3, o.min_plane_inliers / (d * d)));
    plane_step = 1;
  }
  out.times.plane_ms += MillisecondsSince(start);
  // No plane, no table, nothing "on" it: an empty but successful segmentation.
  if (best == s.plane_inliers.size()) {
    out.labels.assign(frame.pixel_count(), 0);
    return out;
  }
  // The multi-plane segmentation returns connected regions; a noisy table
  // can come out in several. Each candidate is scored by all the decimated
  // points within the plane distance of it, the best one wins, and the table
  // is refitted to those points (least squares, through their centroid).
  int inliers = 0;
  Eigen::Vector4f plane = Eigen::Vector4f::Zero();
  for (const pcl::ModelCoefficients& candidate : s.plane_coefficients) {
    const std::vector<float>& c = candidate.values;
    const Eigen::Vector4f p = internal::FacingCamera(Eigen::Vector4f(c[0], c[1], c[2], c[3]));
    const int support = internal::CountNear(*s.cloud, p, o.plane_distance_threshold_m);
    if (support > inliers) inliers = support, plane = p;
  }
  plane = internal::RefitPlane(*s.cloud, plane, o.plane_distance_threshold_m);
  out.table = Plane{plane, internal::CountNear(*s.cloud, plane, o.plane_distance_threshold_m) * d * d};

  // 3. Clusters: connected components of the points on the table.
  start = Clock::now();
  // Workaround, issue 4, 2026-12-14: Debian's PCL 1.13 EuclideanClusterComparator
  // inverts its exclude-label test (compare() returns false when a label is NOT
  // in the exclude set), so it links only the points it should exclude. We give
  // it no labels at all and hide the points that must not be clustered (the
  // table, everything below or far above it) as NaN, which
  // OrganizedConnectedComponentSegmentation skips; tests/engine/perception/
  // segmenter_test.cc pins both the PCL behaviour and this workaround.
  if (s.candidates->width != s.cloud->width || s.candidates->height != s.cloud->height)
    s.candidates->resize(gw, gh);
  s.candidates->is_dense = false;
  for (std::size_t i = 0; i < grid_size; ++i) {
    const pcl::PointXYZ& p = (*s.cloud)[i];
    const bool on_table = InObjectBand(o, plane, p.getVector3fMap());
    (*s.candidates)[i] = on_table ? p : pcl::PointXYZ(kNan, kNan, kNan);
  }
  s.comparator->setInputCloud(s.candidates);
  pcl::OrganizedConnectedComponentSegmentation<pcl::PointXYZ, pcl::Label> components(s.comparator);
  components.setInputCloud(s.candidates);
  s.cluster_label_indices.clear();
  s.cluster_labels.clear();  // see the plane labels above
  components.segment(s.cluster_labels, s.cluster_label_indices);
  const std::size_t min_grid_points =
      static_cast<std::size_t>(std::max(1, o.min_cluster_points / (d * d)));
  s.grid_ids.assign(grid_size, 0);
  std::uint32_t next_id = 1;
  // Clusters too small to be an object may still be a handle cut off its
  // object (see MergeAttachedParts), so the size test comes after refinement.
  const std::size_t min_part_points = std::min(min_grid_points, static_cast<std::size_t>(kMinPartPoints / (d * d)) + 1);
  for (const pcl::PointIndices& cluster : s.cluster_label_indices) {
    if (cluster.indices.size() < (o.refine ? min_part_points : min_grid_points)) continue;
    for (int i : cluster.indices) s.grid_ids[i] = next_id;
    ++next_id;
  }
  out.times.clusters_ms = MillisecondsSince(start);

  // Normals for the refinement, on the clusters' samples only.
  if (o.refine && plane_step > 1) {  // else the whole grid has its normals already
    start = Clock::now();
    s.cluster_indices->clear();
    for (std::size_t i = 0; i < grid_size; ++i)
      if (s.grid_ids[i] != 0) s.cluster_indices->push_back(static_cast<int>(i));
    if (s.normals->width != s.cloud->width || s.normals->height != s.cloud->height)
      s.normals->resize(s.cloud->width, s.cloud->height);
    const pcl::Normal nan_normal(kNan, kNan, kNan);
    std::fill(s.normals->begin(), s.normals->end(), nan_normal);
    if (!s.cluster_indices->empty()) {
      s.normal_estimation.setIndices(s.cluster_indices);
      s.normal_estimation.compute(s.sparse_normals);
      for (std::size_t n = 0; n < s.cluster_indices->size(); ++n)
        (*s.normals)[static_cast<std::size_t>((*s.cluster_indices)[n])] = s.sparse_normals[n];
    }
    out.times.normals_ms += MillisecondsSince(start);
  }

  // 4. Refinement, then back to full resolution.
  start = Clock::now();
  if (o.refine) {
    s.colours.resize(grid_size);
    for (int j = 0; j < gh; ++j)
      for (int i = 0; i < gw; ++i) s.colours[static_cast<std::size_t>(j) * gw + i] = frame.color(i * d, j * d);
    internal::RefinerParams params;
    params.crease_step = std::max(1, o.crease_step_px / d);
    params.crease_cos = std::cos(o.crease_angle_deg * static_cast<float>(M_PI) / 180.0f);
    params.depth_step_factor = o.depth_step_factor;
    params.depth_step_span = std::max(1, kDepthStepSpanPx / d);
    params.colour_edge_threshold = o.colour_edge_threshold;
    params.colour_edge_normal_cos = std::cos(o.colour_edge_normal_angle_deg * static_cast<float>(M_PI) / 180.0f);
    params.core_margin = o.core_margin_px / d;
    params.min_edge_pixels = std::max(1, o.min_edge_pixels / d);
    params.border_edge_fraction = o.border_edge_fraction;
    params.min_piece_points = std::max(1, o.min_piece_points / (d * d));
    params.table = plane;
    params.standing_height_m = o.standing_height_m;
    params.flat_height_m = o.flat_height_m;
    params.side_by_side_border = o.side_by_side_border;
    params.side_by_side_points = std::max(1, o.side_by_side_points / (d * d));
    s.euclidean_ids = s.grid_ids;
    internal::RefineClusters(params, *s.cloud, *s.normals, s.colours, s.grid_ids, s.refiner);
    internal::PartParams parts;
    parts.table = plane;
    parts.gap_m = o.part_gap_m;
    parts.min_clearance_m = o.part_min_clearance_m;
    parts.rim_gap_m = o.cluster_distance_threshold_m;  // closer than full-resolution neighbours may be
    parts.window = std::max(1, kPartWindowPx / d);
    internal::MergeAttachedParts(parts, *s.cloud, s.euclidean_ids, s.grid_ids);
  }
  // Pieces that found no neighbour to join, and small Euclidean clusters that
  // turned out to be no part of anything, are dropped now.
  s.counts.assign(grid_size + 1, 0);
  for (std::uint32_t id : s.grid_ids) ++s.counts[id];
  for (std::uint32_t& id : s.grid_ids)
    if (s.counts[id] < static_cast<int>(min_grid_points)) id = 0;
  if (d == 1) {
    internal::SetClustersFromLabels(s.grid_ids, out);
  } else {
    // Each full-resolution pixel takes the label of the nearest (in 3D) of the
    // up to four decimated samples around it, provided that sample is within
    // the cluster threshold and the pixel itself is on the table. Only the
    // columns where a row of samples has labels are visited.
    const float link = o.cluster_distance_threshold_m * d;
    const float link2 = link * link;
    std::uint32_t max_id = 0;
    s.row_first.assign(gh, gw);
    s.row_last.assign(gh, -1);
    for (int j = 0; j < gh; ++j)
      for (int i = 0; i < gw; ++i) {
        const std::uint32_t id = s.grid_ids[static_cast<std::size_t>(j) * gw + i];
        if (id == 0) continue;
        max_id = std::max(max_id, id);
        s.row_first[j] = std::min(s.row_first[j], i);
        s.row_last[j] = i;
      }
    s.groups.resize(max_id + 1);
    for (std::vector<int>& g : s.groups) g.clear();
    for (int v = 0; v < frame.height; ++v) {
      const int j0 = std::min(v / d, gh - 1), j1 = std::min(j0 + 1, gh - 1);
      const int first = std::min(s.row_first[j0], s.row_first[j1]), last = std::max(s.row_last[j0], s.row_last[j1]);
      if (last < 0) continue;
      const int u_end = std::min(frame.width - 1, last * d + d - 1);
      for (int u = std::max(0, (first - 1) * d); u <= u_end; ++u) {
        const int index = v * frame.width + u;
        const Eigen::Vector3f& p = frame.points[static_cast<std::size_t>(index)];
        if (!std::isfinite(p.z())) continue;
        const int i0 = std::min(u / d, gw - 1), i1 = std::min(i0 + 1, gw - 1);
        const std::size_t candidates[4] = {static_cast<std::size_t>(j0) * gw + i0, static_cast<std::size_t>(j0) * gw + i1,
                                           static_cast<std::size_t>(j1) * gw + i0, static_cast<std::size_t>(j1) * gw + i1};
        std::uint32_t id = 0;
        float best2 = link2;
        for (std::size_t g : candidates) {
          if (s.grid_ids[g] == 0) continue;
          const float dist2 = ((*s.cloud)[g].getVector3fMap() - p).squaredNorm();
          if (dist2 < best2) {
            best2 = dist2;
            id = s.grid_ids[g];
          }
        }
        if (id == 0) continue;
        if (InObjectBand(o, plane, p)) s.groups[id].push_back(index);
      }
    }
    internal::SetClustersFromGroups(s.groups, frame.pixel_count(), out);
  }
  (o.refine ? out.times.refine_ms : out.times.clusters_ms) += MillisecondsSince(start);
  return out;
}

}  // namespace anchoring::perception
