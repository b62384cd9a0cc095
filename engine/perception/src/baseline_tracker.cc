// PCL's tracking module is included here only (it is slow to compile).
#include "anchoring/perception/baseline_tracker.h"

#include <pcl/common/centroid.h>
#include <pcl/common/transforms.h>
#include <pcl/filters/approximate_voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/octree.h>
#include <pcl/tracking/approx_nearest_pair_point_cloud_coherence.h>
#include <pcl/tracking/distance_coherence.h>
#include <pcl/tracking/hsv_color_coherence.h>
#include <pcl/tracking/kld_adaptive_particle_filter_omp.h>

namespace anchoring::perception {

namespace {

using Point = pcl::PointXYZRGBA;
using Cloud = pcl::PointCloud<Point>;
using Particle = pcl::tracking::ParticleXYZRPY;
using Tracker = pcl::tracking::KLDAdaptiveParticleFilterOMPTracker<Point, Particle>;

constexpr float kGrid = 0.002f;  // the tutorial's downsampling_grid_size_

Cloud::Ptr Downsample(const Cloud::ConstPtr& cloud) {
  Cloud::Ptr out(new Cloud);
  pcl::ApproximateVoxelGrid<Point> grid;
  grid.setLeafSize(kGrid, kGrid, kGrid);
  grid.setInputCloud(cloud);
  grid.filter(*out);
  return out;
}

Cloud::Ptr ToCloud(const Frame& frame, const std::vector<int>* pixels) {
  Cloud::Ptr cloud(new Cloud);
  auto add = [&](std::size_t i) {
    const Eigen::Vector3f& p = frame.points[i];
    if (!std::isfinite(p.z())) return;
    Point q;
    q.x = p.x();
    q.y = p.y();
    q.z = p.z();
    q.r = frame.colors[i].r;
    q.g = frame.colors[i].g;
    q.b = frame.colors[i].b;
    q.a = 255;
    cloud->push_back(q);
  };
  if (pixels) {
    for (int i : *pixels) add(static_cast<std::size_t>(i));
  } else {
    for (std::size_t i = 0; i < frame.points.size(); ++i) add(i);
  }
  return cloud;
}

}  // namespace

struct BaselineTrackerPool::Impl {
  int particles;
  int threads;
  std::vector<Tracker::Ptr> trackers;
};

BaselineTrackerPool::BaselineTrackerPool(int particles, int threads)
    : impl_(std::make_unique<Impl>(Impl{particles, threads, {}})) {}

BaselineTrackerPool::~BaselineTrackerPool() = default;

void BaselineTrackerPool::Seed(const Frame& frame, const std::vector<int>& cluster_pixels) {
  // Parameters from PCL's tracking tutorial (tracking_sample.cpp / the
  // "Tracking object in real time" tutorial), with 400 particles.
  std::vector<double> step_covariance(6, 0.015 * 0.015);
  step_covariance[3] *= 40.0;
  step_covariance[4] *= 40.0;
  step_covariance[5] *= 40.0;
  const std::vector<double> initial_noise_covariance(6, 0.00001);
  const std::vector<double> initial_mean(6, 0.0);

  Tracker::Ptr tracker(new Tracker(impl_->threads));
  Particle bin_size;
  bin_size.x = bin_size.y = bin_size.z = 0.1f;
  bin_size.roll = bin_size.pitch = bin_size.yaw = 0.1f;
  tracker->setMaximumParticleNum(impl_->particles);
  tracker->setDelta(0.99);
  tracker->setEpsilon(0.2);
  tracker->setBinSize(bin_size);
  tracker->setTrans(Eigen::Affine3f::Identity());
  tracker->setStepNoiseCovariance(step_covariance);
  tracker->setInitialNoiseCovariance(initial_noise_covariance);
  tracker->setInitialNoiseMean(initial_mean);
  tracker->setIterationNum(1);
  tracker->setParticleNum(impl_->particles);
  tracker->setResampleLikelihoodThr(0.00);
  tracker->setUseNormal(false);

  pcl::tracking::ApproxNearestPairPointCloudCoherence<Point>::Ptr coherence(
      new pcl::tracking::ApproxNearestPairPointCloudCoherence<Point>);
  coherence->addPointCoherence(pcl::tracking::DistanceCoherence<Point>::Ptr(new pcl::tracking::DistanceCoherence<Point>));
  pcl::tracking::HSVColorCoherence<Point>::Ptr colour(new pcl::tracking::HSVColorCoherence<Point>);
  colour->setWeight(1.0);
  coherence->addPointCoherence(colour);
  coherence->setSearchMethod(pcl::search::Octree<Point>::Ptr(new pcl::search::Octree<Point>(0.01)));
  coherence->setMaximumDistance(0.01);
  tracker->setCloudCoherence(coherence);

  Cloud::Ptr target = ToCloud(frame, &cluster_pixels);
  Eigen::Vector4f c;
  pcl::compute3DCentroid(*target, c);
  Eigen::Affine3f trans = Eigen::Affine3f::Identity();
  trans.translation() = c.head<3>();
  Cloud::Ptr centred(new Cloud);
  pcl::transformPointCloud(*target, *centred, trans.inverse());
  tracker->setReferenceCloud(Downsample(centred));
  tracker->setTrans(trans);
  impl_->trackers.push_back(tracker);
}

void BaselineTrackerPool::Update(const Frame& frame) {
  if (impl_->trackers.empty()) return;
  const Cloud::Ptr input = Downsample(ToCloud(frame, nullptr));
  for (const Tracker::Ptr& t : impl_->trackers) {
    t->setInputCloud(input);
    t->compute();
  }
}

std::vector<Eigen::Vector3f> BaselineTrackerPool::positions() const {
  std::vector<Eigen::Vector3f> out;
  for (const Tracker::Ptr& t : impl_->trackers) {
    const Particle p = t->getResult();
    out.emplace_back(p.x, p.y, p.z);
  }
  return out;
}

}  // namespace anchoring::perception
