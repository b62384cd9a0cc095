// PCD reading is the only place in sensor that includes PCL.
#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <Eigen/Dense>
#include <cstring>

#include "anchoring/sensor/recorded_sources.h"
#include "file_names.h"

namespace anchoring::sensor {

namespace fs = std::filesystem;

namespace {

// Least-squares pinhole fit of u = fx * x/z + cx and v = fy * y/z + cy over a
// grid of valid points: recovers the intrinsics an organized cloud was made with.
std::optional<Intrinsics> EstimateIntrinsics(const Frame& frame) {
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  int n = 0;
  for (int v = 0; v < frame.height; v += 4) {
    for (int u = 0; u < frame.width; u += 4) {
      const Eigen::Vector3f& p = frame.point(u, v);
      if (!std::isfinite(p.z()) || p.z() <= 0) continue;
      const double xu = p.x() / p.z(), yv = p.y() / p.z();
      au += Eigen::Vector2d(xu, 1) * Eigen::RowVector2d(xu, 1);
      bu += Eigen::Vector2d(xu, 1) * u;
      av += Eigen::Vector2d(yv, 1) * Eigen::RowVector2d(yv, 1);
      bv += Eigen::Vector2d(yv, 1) * v;
      ++n;
    }
  }
  if (n < 100) return std::nullopt;
  const Eigen::Vector2d su = au.ldlt().solve(bu), sv = av.ldlt().solve(bv);
  if (!(su[0] > 0) || !(sv[0] > 0)) return std::nullopt;
  return Intrinsics{su[0], sv[0], su[1], sv[1]};
}

}  // namespace

PcdSequenceSource::PcdSequenceSource(std::vector<fs::path> paths, RecordedSourceOptions options)
    : paths_(std::move(paths)), options_(options) {}

Status PcdSequenceSource::Open() {
  files_.clear();
  next_ = 0;
  for (const fs::path& path : paths_) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      ANCHORING_ASSIGN_OR_RETURN(std::vector<fs::path> found, FilesEndingWith(path, ".pcd"));
      if (found.empty()) return NotFoundError("no .pcd files in '" + path.string() + "'");
      files_.insert(files_.end(), found.begin(), found.end());
    } else if (fs::is_regular_file(path, ec)) {
      files_.push_back(path);
    } else {
      return NotFoundError("'" + path.string() + "' is neither a .pcd file nor a directory");
    }
  }
  if (files_.empty()) return InvalidArgumentError("the pcd source needs a directory or .pcd files");
  return OkStatus();
}

Result<Frame> PcdSequenceSource::Next() {
  if (next_ >= files_.size()) return OutOfRangeError("end of the pcd sequence");
  const fs::path& file = files_[next_];
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  if (reader.read(file.string(), blob) < 0) return DataLossError("cannot read '" + file.string() + "' as PCD");
  if (blob.height <= 1) return InvalidArgumentError("'" + file.string() + "' is not an organized cloud (height 1)");
  bool has_colour = false;
  for (const auto& field : blob.fields) has_colour |= (field.name == "rgb" || field.name == "rgba");
  pcl::PointCloud<pcl::PointXYZRGBA> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);

  Frame frame = Frame::Organized(static_cast<int>(cloud.width), static_cast<int>(cloud.height), Intrinsics{});
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    if (std::isfinite(p.z)) frame.points[i] = Eigen::Vector3f(p.x, p.y, p.z);
    if (has_colour) frame.colors[i] = Rgb8{p.r, p.g, p.b};
  }
  if (options_.intrinsics) {
    frame.intrinsics = *options_.intrinsics;
  } else if (auto estimated = EstimateIntrinsics(frame)) {
    frame.intrinsics = *estimated;
  }
  const std::optional<Time> stamp = StampFromFileName(file.filename().string());
  frame.stamp = stamp ? *stamp : TimeFromSeconds(next_ / options_.fps);
  frame.sequence = next_;
  ++next_;
  return frame;
}

Status PcdSequenceSource::Rewind() {
  next_ = 0;
  return OkStatus();
}

std::string PcdSequenceSource::description() const {
  std::string where = paths_.size() == 1 ? paths_.front().string() : std::to_string(paths_.size()) + " paths";
  return "pcd:" + where + " (" + std::to_string(files_.size()) + " frames)";
}

}  // namespace anchoring::sensor
