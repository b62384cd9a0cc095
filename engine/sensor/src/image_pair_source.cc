// Image reading is the only place in sensor that includes OpenCV.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "anchoring/sensor/recorded_sources.h"
#include "file_names.h"

namespace anchoring::sensor {

namespace fs = std::filesystem;

namespace {

struct Stamped {
  double t;
  std::string file;
};

// Reads a TUM list ("# comment" lines, then "timestamp filename").
Result<std::vector<Stamped>> ReadTumList(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return NotFoundError("cannot open '" + file.string() + "'");
  std::vector<Stamped> rows;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    Stamped row;
    if (!(fields >> row.t >> row.file))
      return InvalidArgumentError("'" + file.string() + "' line " + std::to_string(line_no) +
                                  " is not 'timestamp filename'");
    rows.push_back(row);
  }
  return rows;
}

// TUM associations.txt: "t_rgb rgb/x.png t_depth depth/y.png" per line.
Result<std::vector<ImagePairSource::Pair>> ReadAssociations(const fs::path& dir) {
  std::ifstream in(dir / "associations.txt");
  std::vector<ImagePairSource::Pair> pairs;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t_rgb = 0, t_depth = 0;
    std::string rgb, depth;
    if (!(fields >> t_rgb >> rgb >> t_depth >> depth))
      return InvalidArgumentError("associations.txt line " + std::to_string(line_no) +
                                  " is not 't_rgb rgb_file t_depth depth_file'");
    // Some tools write depth first; tell the files apart by their folder.
    if (rgb.rfind("depth", 0) == 0 && depth.rfind("rgb", 0) == 0) {
      std::swap(rgb, depth);
      std::swap(t_rgb, t_depth);
    }
    pairs.push_back({dir / rgb, dir / depth, TimeFromSeconds(t_rgb)});
  }
  return pairs;
}

// Associates rgb.txt and depth.txt by nearest timestamp, at most 20 ms apart,
// each depth image used once (TUM's associate.py with its default max_difference).
std::vector<ImagePairSource::Pair> Associate(const fs::path& dir, const std::vector<Stamped>& rgb,
                                             const std::vector<Stamped>& depth) {
  constexpr double kMaxDifference = 0.02;
  std::vector<ImagePairSource::Pair> pairs;
  std::vector<bool> used(depth.size(), false);
  for (const Stamped& r : rgb) {
    std::size_t best = depth.size();
    double best_diff = kMaxDifference;
    for (std::size_t j = 0; j < depth.size(); ++j) {
      const double diff = std::fabs(depth[j].t - r.t);
      if (!used[j] && diff <= best_diff) {
        best = j;
        best_diff = diff;
      }
    }
    if (best == depth.size()) continue;
    used[best] = true;
    pairs.push_back({dir / r.file, dir / depth[best].file, TimeFromSeconds(r.t)});
  }
  return pairs;
}

// Reads one tag's number from the tiny PCL intrinsics XML, inside `section`.
std::optional<double> XmlNumber(const std::string& xml, const std::string& section, const std::string& tag) {
  const std::size_t begin = xml.find("<" + section + ">");
  const std::size_t end = xml.find("</" + section + ">");
  if (begin == std::string::npos || end == std::string::npos) return std::nullopt;
  const std::string body = xml.substr(begin, end - begin);
  const std::regex re("<" + tag + R"(>\s*([-+0-9.eE]+)\s*</)" + tag + ">");
  std::smatch m;
  if (!std::regex_search(body, m, re)) return std::nullopt;
  return std::stod(m[1]);
}

}  // namespace

ImagePairSource::ImagePairSource(fs::path directory, RecordedSourceOptions options)
    : directory_(std::move(directory)), options_(options) {}

Status ImagePairSource::Open() {
  pairs_.clear();
  next_ = 0;
  std::error_code ec;
  if (!fs::is_directory(directory_, ec)) return NotFoundError("'" + directory_.string() + "' is not a directory");
  intrinsics_ = Intrinsics{};
  depth_scale_ = options_.depth_scale;

  if (fs::exists(directory_ / "associations.txt")) {
    layout_ = "tum-associations";
    ANCHORING_ASSIGN_OR_RETURN(pairs_, ReadAssociations(directory_));
  } else if (fs::exists(directory_ / "rgb.txt") && fs::exists(directory_ / "depth.txt")) {
    layout_ = "tum-lists";
    ANCHORING_ASSIGN_OR_RETURN(std::vector<Stamped> rgb, ReadTumList(directory_ / "rgb.txt"));
    ANCHORING_ASSIGN_OR_RETURN(std::vector<Stamped> depth, ReadTumList(directory_ / "depth.txt"));
    pairs_ = Associate(directory_, rgb, depth);
  } else if (fs::is_directory(directory_ / "rgb") && fs::is_directory(directory_ / "depth")) {
    layout_ = "tum-folders";
    ANCHORING_ASSIGN_OR_RETURN(std::vector<fs::path> rgb, FilesEndingWith(directory_ / "rgb", ".png"));
    for (const fs::path& r : rgb) {
      const fs::path d = directory_ / "depth" / r.filename();
      if (fs::exists(d)) pairs_.push_back({r, d, StampFromFileName(r.filename().string())});
    }
  } else {
    ANCHORING_ASSIGN_OR_RETURN(std::vector<fs::path> depth_tiffs, FilesEndingWith(directory_, "_depth.tiff"));
    if (!depth_tiffs.empty()) {
      layout_ = "pcl-tiff";
      for (const fs::path& d : depth_tiffs) {
        std::string stem = d.filename().string();
        stem.resize(stem.size() - std::string("_depth.tiff").size());
        const fs::path r = directory_ / (stem + "_rgb.tiff");
        if (fs::exists(r)) pairs_.push_back({r, d, StampFromFileName(stem)});
      }
      ANCHORING_ASSIGN_OR_RETURN(std::vector<fs::path> xmls, FilesEndingWith(directory_, ".xml"));
      for (const fs::path& x : xmls) {
        if (x.filename().string().rfind("camera_intrinsics", 0) != 0) continue;
        std::ifstream in(x);
        const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const auto fx = XmlNumber(xml, "depth", "focal_length_x"), fy = XmlNumber(xml, "depth", "focal_length_y");
        const auto cx = XmlNumber(xml, "depth", "principal_point_x"), cy = XmlNumber(xml, "depth", "principal_point_y");
        const auto z = XmlNumber(xml, "depth", "z_multiplication_factor");
        if (!fx || !fy || !cx || !cy)
          return InvalidArgumentError("'" + x.string() + "' lacks depth focal_length_x/y or principal_point_x/y");
        intrinsics_ = Intrinsics{*fx, *fy, *cx, *cy};
        if (z && *z > 0) depth_scale_ = 1.0 / *z;
        break;
      }
    } else {
      layout_ = "tum-pairs";
      ANCHORING_ASSIGN_OR_RETURN(std::vector<fs::path> depth_pngs, FilesEndingWith(directory_, "_depth.png"));
      for (const fs::path& d : depth_pngs) {
        std::string stem = d.filename().string();
        stem.resize(stem.size() - std::string("_depth.png").size());
        const fs::path r = directory_ / (stem + ".png");
        if (fs::exists(r)) pairs_.push_back({r, d, StampFromFileName(stem + ".png")});
      }
    }
  }
  if (options_.intrinsics) intrinsics_ = *options_.intrinsics;
  if (pairs_.empty())
    return NotFoundError("no RGB-D image pairs in '" + directory_.string() +
                         "' (looked for associations.txt, rgb.txt + depth.txt, rgb/ + depth/, "
                         "N.png + N_depth.png, *_rgb.tiff + *_depth.tiff)");
  return OkStatus();
}

Result<Frame> ImagePairSource::Next() {
  if (next_ >= pairs_.size()) return OutOfRangeError("end of the image pairs");
  const Pair& pair = pairs_[next_];
  const cv::Mat depth = cv::imread(pair.depth.string(), cv::IMREAD_ANYDEPTH);
  if (depth.empty()) return DataLossError("cannot read depth image '" + pair.depth.string() + "'");
  if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1)
    return InvalidArgumentError("depth image '" + pair.depth.string() + "' is not 16-bit or float single-channel");
  const cv::Mat bgr = cv::imread(pair.rgb.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) return DataLossError("cannot read colour image '" + pair.rgb.string() + "'");
  if (bgr.size() != depth.size())
    return InvalidArgumentError("'" + pair.rgb.string() + "' and '" + pair.depth.string() + "' differ in size");

  const int w = depth.cols, h = depth.rows;
  std::vector<float> metres(static_cast<std::size_t>(w) * h);
  std::vector<Rgb8> colours(metres.size());
  const float inv_scale = static_cast<float>(1.0 / depth_scale_);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      metres[i] = depth.type() == CV_16UC1 ? depth.at<std::uint16_t>(v, u) * inv_scale : depth.at<float>(v, u);
      const cv::Vec3b& c = bgr.at<cv::Vec3b>(v, u);
      colours[i] = Rgb8{c[2], c[1], c[0]};
    }
  }
  Frame frame = Frame::FromDepth(w, h, intrinsics_, metres, std::move(colours));
  frame.stamp = pair.stamp ? *pair.stamp : TimeFromSeconds(next_ / options_.fps);
  frame.sequence = next_;
  ++next_;
  return frame;
}

Status ImagePairSource::Rewind() {
  next_ = 0;
  return OkStatus();
}

std::string ImagePairSource::description() const {
  return "images:" + directory_.string() + " (" + layout_ + ", " + std::to_string(pairs_.size()) + " frames)";
}

}  // namespace anchoring::sensor
