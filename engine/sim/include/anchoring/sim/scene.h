// The simulated kitchen's geometry: shapes built from analytic primitives, the
// twelve object categories at their real sizes, the table, and the camera.
//
// Frames. The table frame has z up and the table top at z = 0; x runs along
// the table's long side, y away from the robot. The camera frame is the
// Frame's (x right, y down, z forward, metres). Every object is modelled in
// its own frame resting on the table: z up, origin at the centre of its
// footprint on the table top, so a pose with identity rotation and position
// (x, y, 0) stands the object upright at (x, y).
//
// All types here are plain values; a Scene is what the Renderer draws.
#ifndef ANCHORING_SIM_SCENE_H_
#define ANCHORING_SIM_SCENE_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"

namespace anchoring::sim {

/// A rigid pose: maps points from an object's frame into the table frame.
struct Pose {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();

  Eigen::Vector3f operator*(const Eigen::Vector3f& p) const { return orientation * p + position; }
  Pose operator*(const Pose& other) const {
    return Pose{orientation * other.position + position, (orientation * other.orientation).normalized()};
  }
  Eigen::Isometry3f ToIsometry() const;
};

/// How a surface answers the depth sensor and the light.
enum class Surface : std::uint8_t {
  kMatte,   // wood, paper, food: Lambertian only
  kGlossy,  // glazed ceramic, plastic: a weak highlight
  kMetal,   // knife blade, grater: a strong highlight; depth lost where it mirrors the projector
  kGlass,   // bottle glass: depth lost where the surface faces the camera (the light goes through)
  kSkin,    // hand and arm
};

/// Procedural colour patterns, evaluated in the object's frame so that they
/// move with the object.
enum class Texture : std::uint8_t {
  kPlain,
  kWoodGrain,    // wavy stripes along x (spoon, cutting board, table)
  kCitrusPeel,   // fine dimples (lemon, orange)
  kGraterHoles,  // a grid of dark holes on the faces
  kCheese,       // a few darker eyes
  kLabel,        // a printed band (bottle label)
  kTiles,        // floor tiles with grout lines
  kPlaster,      // faint blotches (wall)
  kFabric,       // a fine weave (sleeve)
};

struct Material {
  Eigen::Vector3f color = Eigen::Vector3f(0.5f, 0.5f, 0.5f);  // sRGB in [0, 1]
  Texture texture = Texture::kPlain;
  Surface surface = Surface::kMatte;
};

enum class PrimitiveKind : std::uint8_t { kBox, kFrustum, kEllipsoid, kCapsule };

/// One analytic solid in an object's frame. Boxes, frustums and ellipsoids are
/// aligned with the object's axes (a frustum's axis is z); capsules join any
/// two points. A primitive with `carve` set removes its volume from the solid
/// just before it in the Shape (the inside of a mug, the well of a plate);
/// only boxes, frustums and ellipsoids may carve or be carved.
struct Primitive {
  PrimitiveKind kind = PrimitiveKind::kBox;
  Eigen::Vector3f center = Eigen::Vector3f::Zero();        // box, ellipsoid: centre; frustum: centre of the bottom disc; capsule: first end
  Eigen::Vector3f half_extents = Eigen::Vector3f::Zero();  // box: half sizes; ellipsoid: semi-axes
  Eigen::Vector3f end = Eigen::Vector3f::Zero();           // capsule: second end
  float radius_bottom = 0.0f;                              // frustum
  float radius_top = 0.0f;                                 // frustum
  float height = 0.0f;                                     // frustum
  float radius = 0.0f;                                     // capsule
  bool carve = false;
  std::uint8_t material = 0;  // index into Shape::materials

  static Primitive Box(const Eigen::Vector3f& center, const Eigen::Vector3f& half_extents, int material);
  static Primitive Frustum(const Eigen::Vector3f& bottom_center, float radius_bottom, float radius_top, float height,
                           int material);
  static Primitive Cylinder(const Eigen::Vector3f& bottom_center, float radius, float height, int material) {
    return Frustum(bottom_center, radius, radius, height, material);
  }
  static Primitive Ellipsoid(const Eigen::Vector3f& center, const Eigen::Vector3f& semi_axes, int material);
  static Primitive Capsule(const Eigen::Vector3f& end0, const Eigen::Vector3f& end1, float radius, int material);
  /// A copy that carves instead of adding.
  Primitive Carving() const;

  /// The smallest axis-aligned box around the primitive, in the object frame.
  Eigen::AlignedBox3f Bounds() const;
  /// A sphere around the primitive (centre of Bounds(), half its diagonal).
  Eigen::Vector3f bound_center() const { return Bounds().center(); }
  float bound_radius() const { return 0.5f * Bounds().sizes().norm(); }
};

/// An object's geometry and look, in its own frame (see the file comment).
struct Shape {
  std::string category;                // snake_case, e.g. "coffee_mug"
  std::vector<Primitive> primitives;
  std::vector<Material> materials;
  Eigen::AlignedBox3f bounds;          // around the solids (carvings excluded)
  Eigen::Vector3f grip = Eigen::Vector3f::Zero();  // where a hand holds it
  float footprint_radius = 0.0f;       // horizontal radius about the origin, for placement

  /// The centre of `bounds`: what ground truth calls the object's centroid.
  Eigen::Vector3f center() const { return bounds.center(); }
  Eigen::Vector3f size() const { return bounds.sizes(); }
  /// Recomputes bounds from the primitives (call after editing them).
  void UpdateBounds();
};

/// The twelve categories: coffee_mug, beer_bottle, wooden_spoon, soup_bowl,
/// knife, lemon, orange, grater, cheese, cutting_board, cup, plate.
const std::vector<std::string>& Categories();

/// The category's shape at its real size (a mug is 9.5 cm tall, a wooden
/// spoon 30 cm long; every size is documented in shapes.cc).
/// kNotFound for a name that is not in Categories().
Result<Shape> MakeShape(std::string_view category);

/// The camera: a pinhole with Xtion defaults, on a robot's head above the
/// table, looking down at `look_at` on the table top.
struct CameraOptions {
  int width = kDefaultFrameWidth;
  int height = kDefaultFrameHeight;
  Intrinsics intrinsics;                 // fx = fy = 525, cx = 319.5, cy = 239.5
  float height_above_table = 1.0f;       // metres, optical centre above the table top
  float tilt_deg = 55.0f;                // optical axis below the horizontal; 90 looks straight down
  Eigen::Vector2f look_at = Eigen::Vector2f(0.0f, 0.05f);  // table-frame (x, y) the optical axis meets

  /// Throws ProgrammerError naming the value unless every field is usable.
  void Validate() const;
};

/// Camera-to-table transform: table point = pose * camera point. The camera
/// looks along +y of the table, tilted down by tilt_deg.
Eigen::Isometry3f CameraPose(const CameraOptions& camera);

/// The table (a slab), the floor below it and the wall behind it.
struct TableOptions {
  float x_min = -0.70f, x_max = 0.70f;   // table top extent, metres
  float y_min = -0.35f, y_max = 0.55f;
  float thickness = 0.04f;               // the slab's front face shows at the near edge
  float floor_below = 0.75f;             // floor at z = -floor_below
  float wall_y = 1.60f;                  // wall plane y = wall_y
  Material top{Eigen::Vector3f(0.78f, 0.66f, 0.50f), Texture::kWoodGrain, Surface::kMatte};
  Material floor{Eigen::Vector3f(0.45f, 0.44f, 0.42f), Texture::kTiles, Surface::kMatte};
  Material wall{Eigen::Vector3f(0.86f, 0.84f, 0.78f), Texture::kPlaster, Surface::kMatte};
};

/// One thing to draw: a shape at a pose, with the label its pixels get
/// (an object id, or FrameTruth::kOccluderLabel for the hand and arm).
struct SceneObject {
  int id = 0;
  Shape shape;
  Pose pose;
  bool manipulated = false;
};

/// Everything one frame shows.
struct Scene {
  CameraOptions camera;
  TableOptions table;
  std::vector<SceneObject> objects;   // ids 1, 2, ... (the objects with ground truth)
  std::vector<SceneObject> occluder;  // hand, forearm, upper arm: id = FrameTruth::kOccluderLabel
};

}  // namespace anchoring::sim

#endif  // ANCHORING_SIM_SCENE_H_
