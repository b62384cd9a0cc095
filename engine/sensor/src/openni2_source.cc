// The live camera: the only place in anchord that includes PCL's OpenNI2 grabber.
#include <pcl/io/openni2_grabber.h>
#include <pcl/point_types.h>

#include <condition_variable>
#include <mutex>

#include "anchoring/core/log.h"
#include "anchoring/sensor/recorded_sources.h"

namespace anchoring::sensor {

// The grabber calls back on its own thread; the newest frame waits here for
// Next(). Older ones are dropped, so a slow pipeline never builds a backlog.
struct OpenNi2Source::Impl {
  std::unique_ptr<pcl::io::OpenNI2Grabber> grabber;
  std::mutex mutex;
  std::condition_variable ready;
  pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr latest;
  std::uint64_t delivered = 0;
  std::uint64_t dropped = 0;
  Intrinsics intrinsics;
};

OpenNi2Source::OpenNi2Source(std::string device) : device_(std::move(device)) {}

OpenNi2Source::~OpenNi2Source() {
  if (impl_ && impl_->grabber && impl_->grabber->isRunning()) impl_->grabber->stop();
}

Status OpenNi2Source::Open() {
  auto impl = std::make_unique<Impl>();
  try {
    const auto mode = pcl::io::OpenNI2Grabber::OpenNI_VGA_30Hz;
    impl->grabber = std::make_unique<pcl::io::OpenNI2Grabber>(device_, mode, mode);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (what.find("No devices connected") != std::string::npos)
      return NotFoundError("no OpenNI2 device found: connect an Asus Xtion or Kinect (and check its USB power "
                           "and permissions), or choose another --source");
    return UnavailableError("cannot open OpenNI2 device '" + device_ + "': " + what);
  }
  Impl* raw = impl.get();
  std::function<void(const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr&)> on_cloud =
      [raw](const pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr& cloud) {
        std::lock_guard lock(raw->mutex);
        if (raw->latest) ++raw->dropped;
        raw->latest = cloud;
        raw->ready.notify_one();
      };
  try {
    impl->grabber->registerCallback(on_cloud);
    // NaN until the user sets them: then the grabber uses the device's own.
    double fx = 0, fy = 0, cx = 0, cy = 0;
    impl->grabber->getDepthCameraIntrinsics(fx, fy, cx, cy);
    if (std::isfinite(fx) && fx > 0) impl->intrinsics = Intrinsics{fx, fy, cx, cy};
    impl->grabber->start();
  } catch (const std::exception& e) {
    return UnavailableError("OpenNI2 device '" + device_ + "' cannot stream: " + e.what());
  }
  impl_ = std::move(impl);
  return OkStatus();
}

Result<Frame> OpenNi2Source::Next() {
  if (!impl_) return FailedPreconditionError("OpenNI2 source used before Open()");
  pcl::PointCloud<pcl::PointXYZRGBA>::ConstPtr cloud;
  {
    std::unique_lock lock(impl_->mutex);
    if (!impl_->ready.wait_for(lock, std::chrono::seconds(2), [&] { return impl_->latest != nullptr; }))
      return UnavailableError("the OpenNI2 device sent no frame for 2 s");
    cloud = std::move(impl_->latest);
    impl_->latest.reset();
  }
  Frame frame = Frame::Organized(static_cast<int>(cloud->width), static_cast<int>(cloud->height), impl_->intrinsics);
  for (std::size_t i = 0; i < cloud->size(); ++i) {
    const auto& p = (*cloud)[i];
    if (std::isfinite(p.z)) frame.points[i] = Eigen::Vector3f(p.x, p.y, p.z);
    frame.colors[i] = Rgb8{p.r, p.g, p.b};
  }
  // PCL stamps clouds in microseconds since the epoch.
  frame.stamp = Time(Duration(static_cast<std::int64_t>(cloud->header.stamp)));
  frame.sequence = impl_->delivered++;
  return frame;
}

std::string OpenNi2Source::description() const {
  return "openni2:" + (device_.empty() ? std::string("first device") : device_);
}

}  // namespace anchoring::sensor
