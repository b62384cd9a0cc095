// anchord segment FILE.pcd: segment one organized cloud (issue 4) and print
// the table, the objects and the time of each stage; optionally write the
// labels as a PCD file. A thin edge over perception::Segmenter and Describe.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "anchoring/perception/baseline.h"
#include "anchoring/perception/description.h"
#include "anchoring/perception/segmenter.h"
#include "anchoring/sensor/recorded_sources.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

namespace {

using Json = nlohmann::ordered_json;

// x rounded to `per_unit`ths (1e4: to 0.0001); dividing by the exact integer
// keeps the JSON short (0.0336, not 0.033600000000000005).
double Round(double x, double per_unit) { return std::round(x * per_unit) / per_unit; }

Json Vector(const Eigen::Vector3f& v) { return Json::array({Round(v.x(), 1e4), Round(v.y(), 1e4), Round(v.z(), 1e4)}); }

// Writes the frame as an uncompressed binary PCD, organized, with fields
// x y z rgb label (PCL's PointXYZRGBL layout: rgb packed in a float, label a
// uint32): label 0 is no object, k is object k.
Status WriteLabelsPcd(const Frame& frame, const std::vector<std::uint16_t>& labels, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return FailedPreconditionError("cannot write '" + path + "'");
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb label\nSIZE 4 4 4 4 4\n"
      << "TYPE F F F F U\nCOUNT 1 1 1 1 1\nWIDTH " << frame.width << "\nHEIGHT " << frame.height
      << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << frame.pixel_count() << "\nDATA binary\n";
  std::vector<char> record(20);
  for (std::size_t i = 0; i < frame.pixel_count(); ++i) {
    const Eigen::Vector3f& p = frame.points[i];
    const Rgb8& c = frame.colors[i];
    const std::uint32_t rgb = (static_cast<std::uint32_t>(c.r) << 16) | (static_cast<std::uint32_t>(c.g) << 8) | c.b;
    const std::uint32_t label = labels[i];
    std::memcpy(&record[0], p.data(), 12);
    std::memcpy(&record[12], &rgb, 4);
    std::memcpy(&record[16], &label, 4);
    out.write(record.data(), static_cast<std::streamsize>(record.size()));
  }
  if (!out) return FailedPreconditionError("cannot write '" + path + "'");
  return OkStatus();
}

Result<perception::SegmenterOptions> SegmenterOptionsFrom(const po::variables_map& vm) {
  perception::SegmenterOptions o;
  o.decimation = vm["decimation"].as<int>();
  if (o.decimation < 1 || o.decimation > 8)
    return InvalidArgumentError("--decimation must be in [1, 8], not " + std::to_string(o.decimation));
  o.refine = vm.count("no-refine") == 0;
  o.normal_smoothing = vm["normal-smoothing"].as<float>();
  o.normal_max_depth_change = vm["normal-max-depth-change"].as<float>();
  o.min_plane_inliers = vm["min-plane-inliers"].as<int>();
  o.plane_angular_threshold_deg = vm["plane-angle"].as<float>();
  o.plane_distance_threshold_m = vm["plane-distance"].as<float>();
  o.cluster_distance_threshold_m = vm["cluster-distance"].as<float>();
  o.min_cluster_points = vm["min-cluster-points"].as<int>();
  o.min_height_above_table_m = vm["min-height"].as<float>();
  o.max_height_above_table_m = vm["max-height"].as<float>();
  o.crease_angle_deg = vm["crease-angle"].as<float>();
  o.depth_step_factor = vm["depth-step"].as<float>();
  if (!(o.normal_smoothing >= 1)) return InvalidArgumentError("--normal-smoothing must be at least 1 pixel");
  if (!(o.normal_max_depth_change > 0)) return InvalidArgumentError("--normal-max-depth-change must be positive");
  if (o.min_plane_inliers < 3) return InvalidArgumentError("--min-plane-inliers must be at least 3");
  if (!(o.plane_angular_threshold_deg > 0 && o.plane_angular_threshold_deg < 90))
    return InvalidArgumentError("--plane-angle must be in (0, 90) degrees");
  if (!(o.plane_distance_threshold_m > 0)) return InvalidArgumentError("--plane-distance must be positive");
  if (!(o.cluster_distance_threshold_m > 0)) return InvalidArgumentError("--cluster-distance must be positive");
  if (o.min_cluster_points < 1) return InvalidArgumentError("--min-cluster-points must be at least 1");
  if (!(o.min_height_above_table_m < o.max_height_above_table_m))
    return InvalidArgumentError("--min-height must be below --max-height");
  if (!(o.crease_angle_deg > 0 && o.crease_angle_deg < 180))
    return InvalidArgumentError("--crease-angle must be in (0, 180) degrees");
  if (!(o.depth_step_factor > 0)) return InvalidArgumentError("--depth-step must be positive");
  return o;
}

Json ToJson(const std::string& file, const perception::Segmentation& s, const std::vector<Percept>& percepts,
            const perception::StageTimes& median, double median_total, int runs, const std::string& chain) {
  Json plane = nullptr;
  if (s.table) {
    const Eigen::Vector4f& c = s.table->coefficients;
    plane = Json{{"coefficients", Json::array({Round(c[0], 1e6), Round(c[1], 1e6), Round(c[2], 1e6), Round(c[3], 1e6)})},
                 {"inliers", s.table->inliers}};
  }
  Json objects = Json::array();
  for (std::size_t k = 0; k < percepts.size(); ++k) {
    const Percept& p = percepts[k];
    Json categories = Json::array();  // filled by the classifier (the Perceiver), not by segment
    for (const CategoryScore& c : p.categories) categories.push_back({{"category", c.category}, {"probability", c.probability}});
    objects.push_back(Json{{"label", k + 1},
                           {"points", p.point_count},
                           {"centroid", Vector(p.position)},
                           {"bbox", {{"center", Vector(p.box.center)}, {"extents", Vector(p.box.extents)}, {"yaw", Round(p.box.yaw, 1e4)}}},
                           {"image_box", Json::array({p.image_box.x, p.image_box.y, p.image_box.width, p.image_box.height})},
                           {"top_categories", categories}});
  }
  return Json{{"file", file},
              {"chain", chain},
              {"width", s.width},
              {"height", s.height},
              {"plane", plane},
              {"objects", objects},
              {"runs", runs},
              {"ms", {{"normals", Round(median.normals_ms, 1e3)},
                      {"plane", Round(median.plane_ms, 1e3)},
                      {"clusters", Round(median.clusters_ms, 1e3)},
                      {"refine", Round(median.refine_ms, 1e3)},
                      {"describe", Round(median.describe_ms, 1e3)},
                      {"total", Round(median_total, 1e3)}}}};
}

void PrintText(const std::string& file, const perception::Segmentation& s, const std::vector<Percept>& percepts,
               const perception::StageTimes& t, double total, int runs) {
  std::cout << std::fixed << std::setprecision(3) << file << ": " << s.width << "x" << s.height << "\n";
  if (s.table) {
    const Eigen::Vector4f& c = s.table->coefficients;
    std::cout << "table: n = (" << c[0] << ", " << c[1] << ", " << c[2] << "), d = " << c[3] << " m, " << s.table->inliers
              << " inliers\n";
  } else {
    std::cout << "table: none found (so no objects)\n";
  }
  for (std::size_t k = 0; k < percepts.size(); ++k) {
    const Percept& p = percepts[k];
    std::cout << "object " << k + 1 << ": " << p.point_count << " points, centroid (" << p.position.x() << ", "
              << p.position.y() << ", " << p.position.z() << ") m, box " << p.box.extents.x() << " x " << p.box.extents.y()
              << " x " << p.box.extents.z() << " m, yaw " << p.box.yaw << " rad, image box " << p.image_box.x << ","
              << p.image_box.y << " " << p.image_box.width << "x" << p.image_box.height << "\n";
  }
  std::cout << "ms" << (runs > 1 ? " (median of " + std::to_string(runs) + " runs)" : std::string()) << ": normals "
            << t.normals_ms << ", plane " << t.plane_ms << ", clusters " << t.clusters_ms << ", refine " << t.refine_ms
            << ", describe " << t.describe_ms << ", total " << total << "\n";
}

// A float default as --help shows it: 0.02, not 0.0199999996.
po::typed_value<float>* FloatFlag(float value) {
  std::ostringstream text;
  text << value;
  return po::value<float>()->default_value(value, text.str());
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

po::options_description SegmentFlags() {
  const perception::SegmenterOptions d;
  po::options_description desc;
  desc.add_options()
      ("file", po::value<std::string>()->required(), "the organized .pcd cloud to segment (required; also bare)")
      ("json", "print JSON: the plane, each object (points, centroid, bbox, top categories) and each stage's ms")
      ("labels-out", po::value<std::string>(),
       "write the cloud as uncompressed binary PCD (x y z rgb label): 0 no object, k object k")
      ("runs", po::value<int>()->default_value(1), "segment this many times and report each stage's median ms")
      ("baseline", po::value<std::string>(),
       "run the stock-PCL baseline instead: covariance (PCL's demo) or gradient (average 3D gradient)")
      ("decimation", po::value<int>()->default_value(d.decimation), "1 = full resolution, 2 = every 2nd pixel and row")
      ("no-refine", "skip the refinement that splits touching objects")
      ("normal-smoothing", FloatFlag(d.normal_smoothing), "normal smoothing window, pixels")
      ("normal-max-depth-change", FloatFlag(d.normal_max_depth_change),
       "PCL's max depth change factor: the normals' smoothing stops at jumps over 2 * factor * (depth + 1 m)")
      ("min-plane-inliers", po::value<int>()->default_value(d.min_plane_inliers), "least points of the table plane")
      ("plane-angle", FloatFlag(d.plane_angular_threshold_deg), "plane angular threshold, degrees")
      ("plane-distance", FloatFlag(d.plane_distance_threshold_m), "plane distance threshold, m")
      ("cluster-distance", FloatFlag(d.cluster_distance_threshold_m),
       "neighbouring points closer than this are one cluster, m")
      ("min-cluster-points", po::value<int>()->default_value(d.min_cluster_points), "smaller clusters are dropped")
      ("min-height", FloatFlag(d.min_height_above_table_m), "lowest object point above the table, m")
      ("max-height", FloatFlag(d.max_height_above_table_m), "highest object point above the table, m")
      ("crease-angle", FloatFlag(d.crease_angle_deg), "refinement: concave crease angle, degrees")
      ("depth-step", FloatFlag(d.depth_step_factor), "refinement: depth step, times the depth")
      ("config", po::value<std::string>(), "a JSON file with any of these flags as keys");
  return desc;
}

int RunSegment(const po::variables_map& vm) {
  Result<perception::SegmenterOptions> options = SegmenterOptionsFrom(vm);
  if (!options.ok()) return UsageError("segment", options.status().message());
  const int runs = vm["runs"].as<int>();
  if (runs < 1 || runs > 1000) return UsageError("segment", "--runs must be in [1, 1000], not " + std::to_string(runs));
  std::optional<perception::BaselineNormals> baseline;
  if (vm.count("baseline")) {
    const std::string b = vm["baseline"].as<std::string>();
    if (b == "covariance") baseline = perception::BaselineNormals::kCovarianceMatrix;
    else if (b == "gradient") baseline = perception::BaselineNormals::kAverage3dGradient;
    else return UsageError("segment", "--baseline '" + b + "' is not covariance or gradient");
  }
  const std::string file = vm["file"].as<std::string>();

  sensor::PcdSequenceSource source({file}, sensor::RecordedSourceOptions{});
  if (Status s = source.Open(); !s.ok()) {
    std::cerr << "anchord segment: " << s.message() << "\n";
    return kExitFailure;
  }
  Result<Frame> frame = source.Next();
  if (!frame.ok()) {
    std::cerr << "anchord segment: " << frame.status().message() << "\n";
    return kExitFailure;
  }

  perception::Segmenter segmenter(*options);
  perception::BaselineSegmenter stock(perception::BaselineOptions{baseline.value_or(perception::BaselineNormals::kCovarianceMatrix)});
  std::vector<double> normals, plane, clusters, refine, describe, total;
  perception::Segmentation segmentation;
  std::vector<Percept> percepts;
  for (int r = 0; r < runs; ++r) {
    Result<perception::Segmentation> s = baseline ? stock.Segment(*frame) : segmenter.Segment(*frame);
    if (!s.ok()) {
      std::cerr << "anchord segment: " << s.status().message() << "\n";
      return kExitFailure;
    }
    const auto start = std::chrono::steady_clock::now();
    percepts = perception::Describe(*frame, *s);
    s->times.describe_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const perception::StageTimes& t = s->times;
    normals.push_back(t.normals_ms), plane.push_back(t.plane_ms), clusters.push_back(t.clusters_ms);
    refine.push_back(t.refine_ms), describe.push_back(t.describe_ms), total.push_back(t.total_ms());
    segmentation = std::move(s).value();
  }
  perception::StageTimes median{Median(normals), Median(plane), Median(clusters), Median(refine), Median(describe)};

  if (vm.count("labels-out")) {
    if (Status s = WriteLabelsPcd(*frame, segmentation.labels, vm["labels-out"].as<std::string>()); !s.ok()) {
      std::cerr << "anchord segment: " << s.message() << "\n";
      return kExitFailure;
    }
  }
  const std::string chain = !baseline ? "anchord"
                            : *baseline == perception::BaselineNormals::kCovarianceMatrix ? "pcl-demo-covariance"
                                                                                          : "pcl-demo-gradient";
  if (vm.count("json")) std::cout << ToJson(file, segmentation, percepts, median, Median(total), runs, chain).dump() << "\n";
  else PrintText(file, segmentation, percepts, median, Median(total), runs);
  return kExitOk;
}

}  // namespace anchoring::cli
