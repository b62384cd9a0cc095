// The recorded and live FrameSources that read real sensor data.
//
//   PcdSequenceSource   organized .pcd files (x y z rgb/rgba), one frame each
//   ImagePairSource     RGB + depth images: the TUM RGB-D layout (PNG, depth/5000)
//                       or PCL's ImageGrabber TIFF layout with its intrinsics XML
//   DetectionsSource    per-frame JSON of 3D boxes (KIT Bimanual Actions 3d_objects)
//   OpenNi2Source       a live Asus Xtion / Kinect through PCL's OpenNI2 grabber
//
// Recorded sources take frame times from the file names (or the TUM lists),
// and otherwise from `fps`. Each class is not thread-safe (see FrameSource).
#ifndef ANCHORING_SENSOR_RECORDED_SOURCES_H_
#define ANCHORING_SENSOR_RECORDED_SOURCES_H_

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/sensor/frame_source.h"

namespace anchoring::sensor {

struct RecordedSourceOptions {
  /// Frame rate for files whose names carry no time.
  double fps = 30.0;
  /// Overrides the intrinsics that a source reads or estimates.
  std::optional<Intrinsics> intrinsics;
  /// TUM depth PNG scale: depth in metres = value / depth_scale.
  double depth_scale = 5000.0;
};

/// Parses a frame time from a file name: PCL grabber names such as
/// "frame_20121214T142255.814212.pcd" (UTC) or TUM names such as
/// "1305031102.175304.png" (seconds). nullopt when the name has neither.
std::optional<Time> StampFromFileName(const std::string& file_name);

/// Organized .pcd files: a directory (every *.pcd, by name) or a list of files.
/// Intrinsics are estimated from the points by least squares (u = fx x/z + cx)
/// unless given.
class PcdSequenceSource final : public FrameSource {
 public:
  PcdSequenceSource(std::vector<std::filesystem::path> paths, RecordedSourceOptions options);
  Status Open() override;
  Result<Frame> Next() override;
  Status Rewind() override;
  std::string description() const override;
  std::optional<std::size_t> frame_count() const override { return files_.size(); }

 private:
  std::vector<std::filesystem::path> paths_;
  RecordedSourceOptions options_;
  std::vector<std::filesystem::path> files_;
  std::size_t next_ = 0;
};

/// RGB-D image pairs from one directory, in one of these layouts (first match wins):
///   TUM: associations.txt ("t rgb/x.png t depth/y.png"), else rgb.txt + depth.txt
///        associated by nearest time (at most 20 ms apart, as TUM's associate.py),
///        else rgb/ and depth/ folders paired by file name,
///        else plain pairs "N.png" + "N_depth.png";
///   PCL TIFF: "*_rgb.tiff" + "*_depth.tiff", intrinsics and depth scale from
///        "camera_intrinsics_*.xml".
class ImagePairSource final : public FrameSource {
 public:
  ImagePairSource(std::filesystem::path directory, RecordedSourceOptions options);
  Status Open() override;
  Result<Frame> Next() override;
  Status Rewind() override;
  std::string description() const override;
  std::optional<std::size_t> frame_count() const override { return pairs_.size(); }

  /// The layout Open() found: "tum-associations", "tum-lists", "tum-folders", "tum-pairs" or "pcl-tiff".
  const std::string& layout() const { return layout_; }

  struct Pair {
    std::filesystem::path rgb, depth;
    std::optional<Time> stamp;
  };

 private:
  std::filesystem::path directory_;
  RecordedSourceOptions options_;
  std::string layout_;
  std::vector<Pair> pairs_;
  Intrinsics intrinsics_;
  double depth_scale_ = 5000.0;  // raw value / depth_scale_ = metres
  std::size_t next_ = 0;
};

/// Per-frame JSON lists of 3D boxes in the KIT Bimanual Actions layout: a take
/// directory holding 3d_objects/frame_N.json, or that 3d_objects directory.
/// Each object: bounding_box {x0,x1,y0,y1,z0,z1} (metres, camera frame),
/// class_name, certainty, instance_name. Frames are numbered N, at `fps`.
class DetectionsSource final : public FrameSource {
 public:
  DetectionsSource(std::filesystem::path directory, RecordedSourceOptions options);
  Status Open() override;
  Result<Frame> Next() override;
  Status Rewind() override;
  std::string description() const override;
  std::optional<std::size_t> frame_count() const override { return files_.size(); }

 private:
  std::filesystem::path directory_;
  RecordedSourceOptions options_;
  std::vector<std::pair<long, std::filesystem::path>> files_;  // (N, path), by N
  std::size_t next_ = 0;
};

/// A live OpenNI2 device (Asus Xtion Pro Live, Kinect v1) at 640x480, 30 Hz,
/// depth registered to colour. `device` is "" for the first device, "#2" for
/// the second, or a device URI. Open() fails at once with kNotFound when no
/// device is connected; Next() waits at most 2 s for a frame, then kUnavailable.
class OpenNi2Source final : public FrameSource {
 public:
  explicit OpenNi2Source(std::string device);
  ~OpenNi2Source() override;
  Status Open() override;
  Result<Frame> Next() override;
  std::string description() const override;
  bool live() const override { return true; }

  struct Impl;

 private:
  std::string device_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace anchoring::sensor

#endif  // ANCHORING_SENSOR_RECORDED_SOURCES_H_
