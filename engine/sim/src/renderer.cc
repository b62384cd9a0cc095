#include "anchoring/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "intersect.h"
#include "random.h"
#include "texture.h"

namespace anchoring::sim {

namespace {

using Eigen::Matrix3f;
using Eigen::Vector3f;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kPi = static_cast<float>(M_PI);

// What a pixel shows (Renderer::item_): 0 nothing, then the three background
// surfaces, then the objects and the occluder parts.
constexpr int kItemNone = 0;
constexpr int kItemTable = 1;
constexpr int kItemFloor = 2;
constexpr int kItemWall = 3;
constexpr int kFirstObjectItem = 4;
constexpr int kMaxItems = 255;

// One thing to draw, prepared for this frame's camera.
struct Item {
  std::uint16_t label = 0;  // FrameTruth label of its pixels
  int truth_index = -1;     // index into truth.objects; -1 for background and occluder
  const std::vector<Material>* materials = nullptr;
  std::vector<PreparedPrimitive> primitives;
  Matrix3f dir_to_local = Matrix3f::Identity();  // camera-frame ray direction -> item frame
  Vector3f origin_local = Vector3f::Zero();      // camera centre in the item frame
  Vector3f light_local = Vector3f::UnitZ();      // towards the light, item frame
  int u0 = 0, u1 = 0, v0 = 0, v1 = 0;            // screen rectangle [u0, u1) x [v0, v1)
  std::int64_t projected = 0;
};

// The screen rectangle that a camera-frame sphere covers. For each image axis
// the sphere's shadow on the plane of that axis and z is a disc, whose
// tangents from the centre of projection bound every ray that can meet the
// sphere; false when the sphere is behind the camera or off screen.
bool SphereRect(const Vector3f& c, float r, const CameraOptions& camera, Item* item) {
  if (c.z() + r <= kNearestHit) return false;
  item->u0 = 0, item->u1 = camera.width, item->v0 = 0, item->v1 = camera.height;
  if (c.z() - r <= kNearestHit) return true;  // straddles the camera plane: test everything
  auto axis = [&](float lateral, double f, double principal, int size, int* lo, int* hi) {
    const float length = std::hypot(lateral, c.z());
    if (length <= r) return;
    const float centre = std::atan2(lateral, c.z()), half = std::asin(r / length);
    const float a0 = centre - half, a1 = centre + half;
    const float p0 = a0 <= -0.5f * kPi + 1e-3f ? -1e9f : static_cast<float>(f * std::tan(a0) + principal);
    const float p1 = a1 >= 0.5f * kPi - 1e-3f ? 1e9f : static_cast<float>(f * std::tan(a1) + principal);
    *lo = static_cast<int>(std::clamp(std::floor(p0) - 1.0f, 0.0f, static_cast<float>(size)));
    *hi = static_cast<int>(std::clamp(std::ceil(p1) + 2.0f, 0.0f, static_cast<float>(size)));
  };
  axis(c.x(), camera.intrinsics.fx, camera.intrinsics.cx, camera.width, &item->u0, &item->u1);
  axis(c.y(), camera.intrinsics.fy, camera.intrinsics.cy, camera.height, &item->v0, &item->v1);
  return item->u0 < item->u1 && item->v0 < item->v1;
}

// acos on [0, 1] within 7e-5 rad: Abramowitz and Stegun, Handbook of
// Mathematical Functions (1964), 4.4.45.
inline float FastAcos(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return std::sqrt(1.0f - x) * (1.5707288f + x * (-0.2121144f + x * (0.0742610f - 0.0187293f * x)));
}

inline float Pow32(float x) {
  x *= x, x *= x, x *= x, x *= x;
  return x * x;
}

float SpecularWeight(Surface surface) {
  switch (surface) {
    case Surface::kMatte: return 0.0f;
    case Surface::kGlossy: return 0.22f;
    case Surface::kMetal: return 0.55f;
    case Surface::kGlass: return 0.45f;
    case Surface::kSkin: return 0.05f;
  }
  return 0.0f;
}

inline std::uint8_t ToByte(float value) {
  return static_cast<std::uint8_t>(std::clamp(value, 0.0f, 255.0f) + 0.5f);
}

// The yaw of an object about the table normal: the heading of its x axis, or
// of its y (then z) axis when x stands nearly upright.
float ObjectYaw(const Eigen::Quaternionf& orientation) {
  const Matrix3f r = orientation.toRotationMatrix();
  for (int axis : {0, 1, 2}) {
    const Eigen::Vector2f heading = r.col(axis).head<2>();
    if (heading.norm() > 0.5f || axis == 2) return std::atan2(heading.y(), heading.x()) - (axis == 1 ? 0.5f * kPi : 0.0f);
  }
  return 0.0f;
}

}  // namespace

float AxialNoiseSigma(float z, float theta, bool incidence_term) {
  // Nguyen, Izadi and Lovell (2012), fitted on a Kinect v1 over 0.5-3 m.
  float sigma = 0.0012f + 0.0019f * (z - 0.4f) * (z - 0.4f);
  if (incidence_term) {
    // Their extra term for oblique surfaces. They add it beyond 60°; we add it
    // at every angle (under 0.1 mm below 45°), which keeps sigma continuous,
    // and clamp theta at 80°, the grazing limit past which there is no depth.
    const float th = std::clamp(theta, 0.0f, 80.0f * kPi / 180.0f);
    const float ratio = th / (0.5f * kPi - th);
    sigma += 0.0001f / std::sqrt(std::max(z, 0.05f)) * ratio * ratio;
  }
  return sigma;
}

std::vector<ObjectTruth> ObjectTruths(const Scene& scene) {
  const Eigen::Isometry3f table_from_camera = CameraPose(scene.camera);
  const Eigen::Isometry3f camera_from_table = table_from_camera.inverse();
  std::vector<ObjectTruth> out;
  out.reserve(scene.objects.size());
  for (const SceneObject& object : scene.objects) {
    ObjectTruth truth;
    truth.object_id = object.id;
    truth.category = object.shape.category;
    truth.manipulated = object.manipulated;
    truth.position_table = object.pose * object.shape.center();
    truth.position_camera = camera_from_table * truth.position_table;
    truth.orientation_table = object.pose.orientation;
    // The table-aligned box turned by yaw that bounds the shape's bounds.
    const float yaw = ObjectYaw(object.pose.orientation);
    const Eigen::AngleAxisf unturn(-yaw, Vector3f::UnitZ());
    Eigen::AlignedBox3f box;
    const Eigen::AlignedBox3f& b = object.shape.bounds;
    for (int corner = 0; corner < 8; ++corner) {
      const Vector3f local(corner & 1 ? b.max().x() : b.min().x(), corner & 2 ? b.max().y() : b.min().y(),
                           corner & 4 ? b.max().z() : b.min().z());
      box.extend(unturn * (object.pose * local));
    }
    truth.box.center = camera_from_table * (Eigen::AngleAxisf(yaw, Vector3f::UnitZ()) * box.center());
    truth.box.extents = box.sizes();
    truth.box.yaw = yaw;
    out.push_back(std::move(truth));
  }
  return out;
}

// The cached background: see Renderer::UpdateBackground.
struct Renderer::Background {
  CameraOptions camera;  // what it was computed for
  TableOptions table;
  std::vector<float> depth;
  std::vector<std::uint8_t> item;
  std::vector<Vector3f> color;          // noiseless shaded colour, 0-255
  std::vector<float> sigma;             // axial noise, metres
  std::vector<std::uint8_t> returns;    // 1 where the sensor returns depth (range and incidence)
};

namespace {

bool SameMaterial(const Material& a, const Material& b) {
  return a.color == b.color && a.texture == b.texture && a.surface == b.surface;
}

bool SameCamera(const CameraOptions& a, const CameraOptions& b) {
  return a.width == b.width && a.height == b.height && a.intrinsics.fx == b.intrinsics.fx &&
         a.intrinsics.fy == b.intrinsics.fy && a.intrinsics.cx == b.intrinsics.cx &&
         a.intrinsics.cy == b.intrinsics.cy && a.height_above_table == b.height_above_table &&
         a.tilt_deg == b.tilt_deg && a.look_at == b.look_at;
}

bool SameTable(const TableOptions& a, const TableOptions& b) {
  return a.x_min == b.x_min && a.x_max == b.x_max && a.y_min == b.y_min && a.y_max == b.y_max &&
         a.thickness == b.thickness && a.floor_below == b.floor_below && a.wall_y == b.wall_y &&
         SameMaterial(a.top, b.top) && SameMaterial(a.floor, b.floor) && SameMaterial(a.wall, b.wall);
}

// What the sensor and the light make of one surface point.
struct Shading {
  Vector3f rgb;          // noiseless colour, 0-255
  float cos_incidence;   // between the surface normal and the ray, in [0, 1]
};

// Lambertian shading with one directional light plus ambient (Phong's
// ambient + diffuse terms), a Blinn-Phong highlight (exponent 32) on shiny
// surfaces, and the material's texture. All vectors in the item's frame;
// `normal` need not be normalized, `d` is the pixel's ray direction.
Shading Shade(const Material& material, const Vector3f& point, const Vector3f& normal, const Vector3f& d,
              const Vector3f& light, float ambient) {
  const Vector3f view = -d.normalized();
  Vector3f n = normal.normalized();
  float cos_incidence = n.dot(view);
  if (cos_incidence < 0) n = -n, cos_incidence = -cos_incidence;  // a back face seen through a gap
  const Vector3f albedo = Albedo(material, point, n);
  const float lambert = std::max(0.0f, n.dot(light));
  Vector3f rgb = albedo * (ambient + (1.0f - ambient) * lambert);
  if (const float spec = SpecularWeight(material.surface); spec > 0) {
    const Vector3f half = (light + view).normalized();
    const float highlight = spec * Pow32(std::max(0.0f, n.dot(half)));
    rgb += (material.surface == Surface::kMetal ? albedo : Vector3f::Ones()) * highlight;
  }
  return Shading{rgb * 255.0f, cos_incidence};
}

}  // namespace

Renderer::Renderer(RendererOptions options) : options_(std::move(options)) {
  ANCHORING_THROW_UNLESS(options_.light_direction.norm() > 0, options_.light_direction.transpose());
  ANCHORING_THROW_UNLESS(options_.ambient >= 0 && options_.ambient <= 1, options_.ambient);
  const NoiseOptions& n = options_.noise;
  ANCHORING_THROW_UNLESS(n.min_range >= 0 && n.max_range > n.min_range, n.min_range, n.max_range);
  ANCHORING_THROW_UNLESS(n.quantization >= 0 && n.color_sigma >= 0, n.quantization, n.color_sigma);
  ANCHORING_THROW_UNLESS(n.edge_threshold >= 0 && n.projector_baseline >= 0, n.edge_threshold, n.projector_baseline);
  for (float p : {n.edge_dropout_far, n.edge_dropout_near, n.glass_dropout, n.metal_dropout})
    ANCHORING_THROW_UNLESS(p >= 0 && p <= 1, p);
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::UpdateBackground(const Scene& scene) {
  if (background_ && SameCamera(background_->camera, scene.camera) && SameTable(background_->table, scene.table))
    return;
  const CameraOptions& camera = scene.camera;
  const TableOptions& table = scene.table;
  const NoiseOptions& noise = options_.noise;
  auto bg = std::make_unique<Background>();
  bg->camera = camera;
  bg->table = table;
  const int width = camera.width, height = camera.height;
  const std::size_t pixel_count = static_cast<std::size_t>(width) * height;
  bg->depth.assign(pixel_count, kInf);
  bg->item.assign(pixel_count, kItemNone);
  bg->color.assign(pixel_count, Vector3f::Zero());
  bg->sigma.assign(pixel_count, 0.0f);
  bg->returns.assign(pixel_count, 0);

  const Eigen::Isometry3f table_from_camera = CameraPose(camera);
  const Matrix3f r = table_from_camera.linear();
  const Vector3f o = table_from_camera.translation();
  const Vector3f light = options_.light_direction.normalized();
  const float cos_grazing = std::cos(noise.grazing_limit_deg * kPi / 180.0f);
  const Vector3f slab_center(0.5f * (table.x_min + table.x_max), 0.5f * (table.y_min + table.y_max),
                             -0.5f * table.thickness);
  const Vector3f slab_half(0.5f * (table.x_max - table.x_min), 0.5f * (table.y_max - table.y_min),
                           0.5f * table.thickness);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Vector3f d = r * Vector3f(static_cast<float>((u - camera.intrinsics.cx) / camera.intrinsics.fx),
                                      static_cast<float>((v - camera.intrinsics.cy) / camera.intrinsics.fy), 1.0f);
      const std::size_t p = static_cast<std::size_t>(v) * width + u;
      float best = kInf;
      int item = kItemNone;
      Vector3f normal = Vector3f::Zero();
      float t0, t1;
      Vector3f n0, n1;
      if (BoxSpan(slab_center, slab_half, o, d, &t0, &t1, &n0, &n1) && t0 > kNearestHit) {
        best = t0, item = kItemTable, normal = n0;
      }
      if (d.z() < 0) {
        const float t = (-table.floor_below - o.z()) / d.z();
        if (t > kNearestHit && t < best) best = t, item = kItemFloor, normal = Vector3f::UnitZ();
      }
      if (d.y() > 0) {
        const float t = (table.wall_y - o.y()) / d.y();
        if (t > kNearestHit && t < best) best = t, item = kItemWall, normal = -Vector3f::UnitY();
      }
      if (item == kItemNone) continue;
      const Material& material = item == kItemTable ? table.top : item == kItemFloor ? table.floor : table.wall;
      const Shading shading = Shade(material, o + best * d, normal, d, light, options_.ambient);
      bg->depth[p] = best;
      bg->item[p] = static_cast<std::uint8_t>(item);
      bg->color[p] = shading.rgb;
      bg->sigma[p] = AxialNoiseSigma(best, FastAcos(shading.cos_incidence), noise.incidence_term);
      bg->returns[p] = best >= noise.min_range && best <= noise.max_range && shading.cos_incidence >= cos_grazing;
    }
  }
  background_ = std::move(bg);
}

RenderedFrame Renderer::Render(const Scene& scene, std::uint64_t noise_seed) {
  const CameraOptions& camera = scene.camera;
  camera.Validate();
  const int width = camera.width, height = camera.height;
  const std::size_t pixel_count = static_cast<std::size_t>(width) * height;
  ANCHORING_THROW_UNLESS(scene.objects.size() + scene.occluder.size() + kFirstObjectItem <= kMaxItems,
                         scene.objects.size(), scene.occluder.size());
  const NoiseOptions& noise = options_.noise;

  UpdateBackground(scene);
  const Background& bg = *background_;
  depth_ = bg.depth;
  item_ = bg.item;
  primitive_.resize(pixel_count);  // read only where an object wrote it
  normal_.resize(pixel_count);
  shadow_.assign(pixel_count, 0);

  const Eigen::Isometry3f table_from_camera = CameraPose(camera);
  const Matrix3f camera_rotation = table_from_camera.linear();
  const Vector3f camera_origin = table_from_camera.translation();
  const Eigen::Isometry3f camera_from_table = table_from_camera.inverse();
  const Vector3f light = options_.light_direction.normalized();

  // The ray of pixel (u, v) in the camera frame is (xs[u], ys[v], 1), so the
  // ray parameter t is the depth z along the optical axis.
  std::vector<float> xs(width), ys(height);
  for (int u = 0; u < width; ++u) xs[u] = static_cast<float>((u - camera.intrinsics.cx) / camera.intrinsics.fx);
  for (int v = 0; v < height; ++v) ys[v] = static_cast<float>((v - camera.intrinsics.cy) / camera.intrinsics.fy);

  // --- Items: each object and occluder part in its own frame, after the
  // background's three (which live in the cache).
  std::vector<Item> items(kFirstObjectItem);
  std::vector<ObjectTruth> truths = ObjectTruths(scene);
  auto add_item = [&](const SceneObject& object, std::uint16_t label, int truth_index) {
    Item item;
    item.label = label;
    item.truth_index = truth_index;
    item.materials = &object.shape.materials;
    item.primitives = Prepare(object.shape.primitives);
    const Matrix3f object_rotation = object.pose.orientation.toRotationMatrix();
    item.dir_to_local = object_rotation.transpose() * camera_rotation;
    item.origin_local = object_rotation.transpose() * (camera_origin - object.pose.position);
    item.light_local = object_rotation.transpose() * light;
    if (options_.cull) {
      const Vector3f center_camera = camera_from_table * (object.pose * object.shape.bounds.center());
      const float radius = 0.5f * object.shape.bounds.sizes().norm() * 1.001f + 1e-4f;
      if (!SphereRect(center_camera, radius, camera, &item)) item.u1 = item.u0;  // nothing to test
    } else {
      item.u0 = 0, item.u1 = width, item.v0 = 0, item.v1 = height;
    }
    items.push_back(std::move(item));
  };
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    add_item(scene.objects[i], static_cast<std::uint16_t>(scene.objects[i].id), static_cast<int>(i));
  for (const SceneObject& part : scene.occluder) add_item(part, FrameTruth::kOccluderLabel, -1);

  // --- Objects: ray-test each inside its screen rectangle, z-buffered.
  for (std::size_t i = kFirstObjectItem; i < items.size(); ++i) {
    Item& item = items[i];
    const Matrix3f& m = item.dir_to_local;
    for (int v = item.v0; v < item.v1 && item.u0 < item.u1; ++v) {
      const Vector3f row = m.col(1) * ys[v] + m.col(2);
      for (int u = item.u0; u < item.u1; ++u) {
        const Vector3f d = row + m.col(0) * xs[u];
        float t;
        Vector3f n;
        int primitive;
        if (!IntersectShape(item.primitives, item.origin_local, d, options_.cull, &t, &n, &primitive)) continue;
        ++item.projected;
        const std::size_t p = static_cast<std::size_t>(v) * width + u;
        if (t < depth_[p]) {
          depth_[p] = t;
          item_[p] = static_cast<std::uint8_t>(i);
          primitive_[p] = static_cast<std::uint8_t>(primitive);
          normal_[p] = n;
        }
      }
    }
  }

  // --- The projector's shadow. The IR projector sits `baseline` to the
  // camera's right (+x), so a foreground edge hides the projector's light from
  // the background just left of it, over fx * b * (1/z_near - 1/z_far) pixels
  // (Khoshelham and Elberink, "Accuracy and resolution of Kinect depth data",
  // Sensors 2012, for the geometry of disparity).
  const float relative_edge = noise.edge_threshold;
  if (noise.projector_baseline > 0) {
    const float fb = static_cast<float>(camera.intrinsics.fx) * noise.projector_baseline;
    for (int v = 0; v < height; ++v) {
      const float* row = &depth_[static_cast<std::size_t>(v) * width];
      std::uint8_t* shadow_row = &shadow_[static_cast<std::size_t>(v) * width];
      for (int u = 1; u < width; ++u) {
        const float near = row[u], far = row[u - 1];
        if (!(near < kInf) || !(far > near * (1.0f + relative_edge))) continue;
        const float far_depth = far < kInf ? far : noise.max_range;
        const int band = static_cast<int>(fb * (1.0f / near - 1.0f / far_depth) + 0.5f);
        for (int s = u - 1; s >= 0 && s >= u - band; --s)
          if (row[s] > near * (1.0f + relative_edge)) shadow_row[s] = 1;
      }
    }
  }

  // --- Shading, depth faults and noise, one pixel at a time in row-major
  // order with one random word per pixel (which keeps runs bit-identical):
  // bits 0-11 the depth noise, 14-25, 28-39, 42-53 the colour noise, 56-63
  // the dropout draw.
  RenderedFrame out;
  Frame& frame = out.frame;
  frame.width = width;
  frame.height = height;
  frame.intrinsics = camera.intrinsics;
  frame.points.resize(pixel_count);  // Eigen leaves these uninitialised: every pixel is written once below
  frame.colors.resize(pixel_count);
  out.truth.labels.assign(pixel_count, 0);
  Rng rng(noise_seed);
  const GaussianTable& gauss = GaussianTable::Get();
  const float cos_grazing = std::cos(noise.grazing_limit_deg * kPi / 180.0f);
  const float q = noise.quantization, inv_q = q > 0 ? 1.0f / q : 0.0f;
  const float color_sigma = noise.color_sigma;
  const float no_depth = std::numeric_limits<float>::quiet_NaN();
  std::vector<std::int64_t> visible(items.size(), 0);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const std::size_t p = static_cast<std::size_t>(v) * width + u;
      const int it = item_[p];
      const std::uint64_t bits = rng.Next();
      const Vector3f d_camera(xs[u], ys[v], 1.0f);
      if (it == kItemNone) {  // nothing there: no depth, black
        frame.points[p] = Vector3f::Constant(no_depth);
        frame.colors[p] = Rgb8{};
        continue;
      }
      const float t = depth_[p];
      Vector3f rgb;
      bool returns;
      float sigma;
      Surface surface = Surface::kMatte;
      float cos_incidence = 1.0f;
      if (it < kFirstObjectItem) {
        rgb = bg.color[p];
        returns = bg.returns[p];
        sigma = bg.sigma[p];
      } else {
        const Item& item = items[it];
        ++visible[it];
        out.truth.labels[p] = item.label;
        const Vector3f d = item.dir_to_local * d_camera;
        const Material& material = (*item.materials)[item.primitives[primitive_[p]].material];
        const Shading shading =
            Shade(material, item.origin_local + t * d, normal_[p], d, item.light_local, options_.ambient);
        rgb = shading.rgb;
        surface = material.surface;
        cos_incidence = shading.cos_incidence;
        returns = t >= noise.min_range && t <= noise.max_range && cos_incidence >= cos_grazing;
        sigma = AxialNoiseSigma(t, noise.incidence_term ? FastAcos(cos_incidence) : 0.0f, noise.incidence_term);
      }
      frame.colors[p] = Rgb8{ToByte(rgb.x() + color_sigma * gauss[bits >> 14]),
                             ToByte(rgb.y() + color_sigma * gauss[bits >> 28]),
                             ToByte(rgb.z() + color_sigma * gauss[bits >> 42])};

      // Depth: does the sensor return anything here?
      float z = no_depth;
      if (returns && !shadow_[p]) {
        float drop = 0.0f;
        const float up = v > 0 ? depth_[p - width] : t, down = v + 1 < height ? depth_[p + width] : t;
        const float left = u > 0 ? depth_[p - 1] : t, right = u + 1 < width ? depth_[p + 1] : t;
        const float nearest = std::min(std::min(up, down), std::min(left, right));
        const float farthest = std::max(std::max(up, down), std::max(left, right));
        if (nearest < t * (1.0f - relative_edge)) drop = noise.edge_dropout_far;
        else if (farthest > t * (1.0f + relative_edge)) drop = noise.edge_dropout_near;
        if (surface == Surface::kGlass && cos_incidence > noise.glass_facing_cos) drop = std::max(drop, noise.glass_dropout);
        if (surface == Surface::kMetal && cos_incidence > noise.metal_mirror_cos) drop = std::max(drop, noise.metal_dropout);
        if (!(drop > 0 && static_cast<float>(bits >> 56) < drop * 256.0f)) {
          // Axial noise along the pixel's ray, then 1 mm steps. The point
          // stays on its pixel's ray: only z changes, x and y follow.
          z = noise.depth_noise ? t + sigma * gauss[bits] : t;
          if (q > 0) z = q * static_cast<float>(static_cast<std::int64_t>(z * inv_q + 0.5f));
        }
      }
      frame.points[p] = d_camera * z;  // NaN z: NaN x and y too
    }
  }

  for (std::size_t i = kFirstObjectItem; i < items.size(); ++i) {
    if (items[i].truth_index < 0) continue;
    ObjectTruth& truth = truths[items[i].truth_index];
    truth.visible_pixels = static_cast<int>(visible[i]);
    truth.projected_pixels = static_cast<int>(items[i].projected);
  }
  out.truth.objects = std::move(truths);
  return out;
}

}  // namespace anchoring::sim
