// TrackerPool: one particle filter per object, seeded from its segmented
// cluster (paper §3.1: "a pool of particle filters, one filter for each
// detected object", after Rusu and Cousins 2011, PCL's tracking module).
//
// Each filter tracks the 6-DOF pose of a reference model (a subsample of
// the seed cluster's points and colours, relative to its centroid): the
// centroid's translation and a rotation about it, as PCL's tracker does, with
// a constant-velocity motion model in both. A hand turns a spoon upright; a
// translation-only filter slides off it. Unlike PCL's tracker, which finds each model
// point's nearest neighbour with an octree, the likelihood uses *projective
// association*: a model point moved by a particle is projected through the
// intrinsics and compared with the organized frame's point at that pixel. That
// costs a few array lookups per point instead of a tree search, and it tells
// occlusion apart from absence: an observed point clearly in front of the
// model point is an occluder (no evidence either way), one behind it or
// missing is evidence against the particle. The observation compared can be
// the best match within search_radius_px of that pixel (1: 3x3): a thin
// tool seen edge-on is a line a few pixels wide, which a pose a pixel off
// would otherwise miss altogether.
//
// Each frame can be weighed in annealing_layers layers (an annealed particle
// filter, Deutscher, Blake and Reid 2000; the paper's PCL tracker weighs
// once): softer weights and the motion model's walk first, then narrower
// walks about the survivors. A stirred spoon turns 0.15-0.27 rad a frame,
// beyond one walk of 0.04 rad. TrackerOptions::Annealed() (100 particles in
// 3 layers, a 3x3 window) keeps more of the carried tools than the struct's
// own defaults (one layer, one pixel), and is the Perceiver's filter
// (PerceiverOptions::tracker; README, Known gaps).
//
// A still object is held: once its estimate has stayed near its mean for a
// few frames, the filter is not run while the frame does not contradict the
// object there (an occluder in front is no evidence that it moved; the table
// seen where it lay, or another colour at its depth, is). That keeps a knife
// that the hand covers from sliding onto the hand, and saves the filter its work.
//
// A held object that a fist grips can be carried (carry_in_grip): while the
// track is held, an occluder in contact with much of a model that mostly
// does not show is taken as a fist (the track is *armed*), and its centre
// is followed by a mean shift over the points near it in its colour (it
// is disarmed when the contact falls under half of that). The carry
// starts once that centre has settled (the hand arriving drags
// nothing) and then moves, or once the hold is contradicted at least 3
// frames after arming (sooner, what touches the object is as likely the
// object itself, lifted while still held). It starts from where the object
// lay. While less than grip_pin_visible of it shows, each particle turns
// the object about a pivot fixed in the fist (grip_pivot_depth_m behind its
// visible centre), so the few points that show fix its turn, not its place;
// with more showing the filter runs free and the pivot follows its
// estimate. A carried object out of sight is occluded, not unsupported. The
// carry ends when a pose it was carried through fits better than the
// carried one for grip_release_frames frames, with half of it showing there
// (the fist let go and moved on); it stays there, at rest. Re-learning a
// track's model ends its grip. Issue 4, 2026-12-25: the knife under the
// fist shows 15-20% of itself while it is lifted, and the wrong pose
// explains that sliver as well as the true one.
//
// Inputs:  organized Frames; Seed() with a cluster's pixel indices.
// Outputs: tracks() with each track's position (model centroid), velocity,
//          support and visibility; DropLost() removes tracks without support.
// Deterministic for a given seed, whatever TrackerOptions::threads. Not
// thread-safe: one thread calls it (Update runs the filters on its own threads).
#ifndef ANCHORING_PERCEPTION_TRACKER_H_
#define ANCHORING_PERCEPTION_TRACKER_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/ids.h"

namespace anchoring::perception {

struct TrackerOptions {
  int particles = 200;                 // per track
  int model_points = 150;              // reference points sampled from the seed cluster
  // Each frame the particles are weighed and resampled annealing_layers
  // times: layer k (from 0) at annealing_temperature_ratio^(layers-1-k)
  // times the last one's temperature, after a walk of annealing_walk_ratio^k
  // times the motion model's (Deutscher, Blake and Reid 2000). 1: weighed once.
  int annealing_layers = 1;
  float annealing_temperature_ratio = 2.0f;
  float annealing_walk_ratio = 0.5f;
  // A model point is compared with the best-matching observation within this
  // many pixels of its projection (0: that pixel alone).
  int search_radius_px = 0;
  float motion_sigma_m = 0.006f;       // random-walk std of the translation per frame (30 Hz)
  float velocity_damping = 0.7f;       // fraction of the estimated (linear and angular) velocity kept per frame
  bool track_rotation = true;          // particles carry a rotation about the model centroid (6-DOF), else translation only
  float rotation_sigma_rad = 0.04f;    // random-walk std of the rotation per frame and axis (2.3 degrees)
  float distance_sigma_m = 0.008f;     // std of a model point's 3D distance to its observation
  float color_sigma = 0.12f;           // std of the chromaticity difference (r, g of r+g+b)
  // Chromaticity is noise in the dark: a black knife handle has the skin's
  // (0.39, 0.32 against 0.42, 0.32), and a knife's filter slid onto the hand
  // that covered it. So a model point and an observation of which one is
  // dark (the mean of r, g and b under dark_brightness, 0-255) and the other
  // more than max_brightness_ratio times brighter (each plus 10, the
  // sensor's noise) do not match in colour, whatever their chromaticity.
  // Shading within the ratio, and among bright colours, costs nothing.
  // 0: chromaticity alone.
  float max_brightness_ratio = 0.0f;
  float dark_brightness = 50.0f;
  float occlusion_margin_m = 0.02f;    // observed this much in front of the model point = occluded
  // The cost of an occluded model point, in the likelihood's units (a point
  // costs its squared depth and colour distances in sigmas, at most 9 each):
  // no evidence either way. At 2 it costs as much as a match one sigma off
  // in both, so a filter whose fit to what shows is worse than that slides
  // its model under the hand that covers the object, and from there only
  // coasts: the true pose still costs a little less (tracker_test). At 4
  // the daemon's filter keeps more of the tools the hand carries, but loses
  // the spoon for a few frames on two of the perception test's seeds, and
  // anchoring is worse: a track that stays with a tool but off it, not lost, makes
  // its anchor a false positive (issue 4, 2026-12-24: README, Known gaps;
  // `anchord evaluate tracking|anchoring --occluded-cost C` measures it).
  float occluded_cost = 2.0f;
  float min_visible_fraction = 0.25f;  // below this, the filter only predicts (the object is occluded)
  float min_support = 0.3f;            // inlier fraction below which a frame does not support the track
  float footprint_distance_m = 0.025f; // a model point this close to its observation is in the footprint
  int lost_after_frames = 30;          // unsupported (not occluded) frames before a track is lost; 1 s at 30 Hz
  int lost_after_occluded_frames = 45; // occluded frames in a row before a track is lost; 1.5 s at 30 Hz
  // A still object stays put until the frame contradicts it there: an object
  // on a table moves only when something moves it, and a hand covering it is
  // no evidence that it did (the filter would otherwise slide off it onto
  // the hand, where more of its points find a match than under the hand).
  bool hold_still = true;
  int still_frames_to_hold = 8;        // frames the estimate stayed within still_radius_m of its mean before it is held there
  float still_radius_m = 0.01f;
  float hold_max_contradiction = 0.3f; // held while at most this fraction of its unoccluded points contradict it
  // Given the table (Update's plane): a model point lower than
  // table_min_height_m above it is in the table (each was learnt above the
  // segmenter's 7 mm cut), and an observation within table_band_m of it is
  // the bare table; both are evidence against the pose, however near in
  // depth (a thin object lifted off the table leaves a table its model fits).
  bool table_evidence = true;
  float table_min_height_m = 0.007f;
  float table_band_m = 0.005f;
  // Carried in a grip (see above). The fist: the points within
  // grip_radius_m of its centre whose chromaticity is within
  // grip_colour_gate of the fist's colour (the contact's, refined by the
  // first mean shift), their mean iterated grip_iterations
  // times a frame from its last centre (while carried, moved by its last
  // step: a carried fist moves up to 3 cm a frame).
  bool carry_in_grip = false;
  float grip_contact_m = 0.06f;        // an occluder this near in front of a model point (beyond occlusion_margin_m) touches it
  float grip_min_contact = 0.15f;      // armed: a held track with this fraction of its model touched
  float grip_max_visible = 0.5f;       // and less than this fraction showing (a spoon in the hand mostly shows)
  float grip_radius_m = 0.04f;
  float grip_colour_gate = 0.06f;
  int grip_iterations = 3;
  float grip_settle_m = 0.0015f;       // the fist has settled after 3 frames of steps under this (the hand arriving)
  float grip_start_m = 0.004f;         // the carry starts once the settled fist moved this far
  float grip_pivot_depth_m = 0.02f;    // the pivot: this far behind the fist's visible centre, along the ray
  float grip_pin_visible = 0.5f;       // below this fraction showing, the object turns about the pivot
  float grip_rotation_ratio = 3.0f;    // with a rotation walk this many times wider
  float grip_noise_m = 0.002f;         // and this translation noise about where the pivot puts it
  float grip_release_visible = 0.5f;   // let go: a pose it was carried through fits better, with this fraction showing there,
  int grip_release_frames = 2;         // this many frames in a row
  std::uint64_t seed = 1;               // with a track's id, seeds its random stream
  int threads = 2;                      // filters updated at once (the reference robot's cores); the result does not depend on it

  /// The annealed filter: 100 particles in 3 layers, each model point against
  /// the best match in the 3x3 pixels about its projection. It keeps more
  /// of the tools the hand carries than the struct's defaults (the
  /// single-layer filter), at about 5 times their cost, and is the
  /// Perceiver's default (README, Known gaps). It weighs a frame while 10%
  /// of its model shows, not 25%: a knife shows 15-18% of itself while the
  /// fist lifts it (issue 4, 2026-12-22, `anchord evaluate tracking
  /// --scenarios 20`: 59 of 80 kept against 55 on seeds 1-20, 51 against 49
  /// on seeds 21-40). And it tells a dark colour from one 3 times
  /// brighter (issue 4, 2026-12-23, the same command: 61 of 80 kept against
  /// 59, knives 12 against 6; 59 against 51 on seeds 21-40, knives 11
  /// against 4). And it carries a held object in the fist that closes over
  /// it (issue 4, 2026-12-25, the same command on seeds 1-40 under
  /// `--tracker-seed` 1 and 2: 252 of 320 kept against 253, knives 46
  /// against 43, 23% fewer frames lost; the knives of slice seeds 1 and 2
  /// kept under draws 1-3, where none kept them before).
  static TrackerOptions Annealed() {
    TrackerOptions o;
    o.particles = 100;
    o.annealing_layers = 3;
    o.search_radius_px = 1;
    o.min_visible_fraction = 0.10f;
    o.max_brightness_ratio = 3.0f;
    o.carry_in_grip = true;
    return o;
  }
};

struct TrackState {
  TrackId id;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // camera frame, metres: the tracked centroid
  Eigen::Vector3f velocity = Eigen::Vector3f::Zero();  // metres per frame
  // How the object has turned about `position` since its model was learnt
  // (camera frame; the model's points are at position + orientation * offset),
  // and that rotation's angle.
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  float rotation_rad = 0.0f;
  std::uint64_t model_generation = 0;  // changes whenever the model is (re-)learnt (seed, revive,
                                       // refresh): the position is the centroid of the surface
                                       // seen then, carried along since
  float support = 0.0f;   // fraction of visible model points that matched the frame (depth and colour), at the estimate
  float visible = 0.0f;   // fraction of model points neither occluded nor out of view
  int unsupported_frames = 0;
  int occluded_frames = 0;  // in a row: frames it only predicted (less than min_visible_fraction visible)
  std::uint64_t age_frames = 0;
  int still_frames = 0;     // in a row: frames the estimate stayed within still_radius_m of its mean (not counting held ones)
  bool held = false;        // this frame: still, and not contradicted where it was
  bool carried = false;     // this frame: carried in a grip (TrackerOptions::carry_in_grip)
};

class TrackerPool {
 public:
  explicit TrackerPool(TrackerOptions options);
  ~TrackerPool();
  TrackerPool(TrackerPool&&) noexcept;
  TrackerPool& operator=(TrackerPool&&) noexcept;

  /// Seeds a new track from a cluster of `frame` (pixel indices v*width+u with
  /// finite points). Returns its id. A cluster with no finite point is a
  /// programmer error.
  TrackId Seed(const Frame& frame, const std::vector<int>& cluster_pixels);

  /// Seeds a track under an id it had before (a track that lost its object
  /// and found it again). The id must not be live; ProgrammerError if it is.
  void Revive(TrackId id, const Frame& frame, const std::vector<int>& cluster_pixels);

  /// Re-learns a track's reference model from a cluster that is known to be
  /// that object alone (e.g. after it turned), keeping its id and motion.
  /// Returns false when no track has that id.
  bool Refresh(TrackId id, const Frame& frame, const std::vector<int>& cluster_pixels);

  /// Predicts, weighs and resamples every track on a new organized frame.
  /// `table_plane` is the supporting plane (Segmenter's Plane: n·p + d is the
  /// height above it), or zero when there is none. Footprint() uses the last
  /// one given.
  void Update(const Frame& frame, const Eigen::Vector4f& table_plane = Eigen::Vector4f::Zero());

  /// Removes the tracks unsupported for lost_after_frames frames, or occluded
  /// for lost_after_occluded_frames frames in a row; returns their ids. (An
  /// occluded track has no evidence: after a while the object may as well
  /// have been carried away behind the occluder.)
  std::vector<TrackId> DropLost();

  /// Whether a track may be carried in a grip (TrackerOptions::carry_in_grip;
  /// every track may, until told otherwise): not the hand's own track, which
  /// a fist would otherwise carry by itself. False ends a carry.
  void SetCarriable(TrackId id, bool carriable);

  /// Removes one track; false if there was none.
  bool Drop(TrackId id);

  /// The pixels (v * width + u) where the track's model, at its current
  /// estimate, agrees with `frame`: model points that project into the image
  /// onto an observed point within footprint_distance_m of them and within
  /// 2 color_sigma of their colour (occluded
  /// and missing ones are left out, and so is the bare table). Empty when no track has that id. What
  /// the track explains of a segmented frame (the Perceiver's association).
  std::vector<int> Footprint(TrackId id, const Frame& frame) const;

  /// The likelihood's cost of the track's model placed at `position` (its
  /// centroid) turned by `orientation` (as TrackState's), against the frame
  /// last given to Update, which `frame` must be: the sum over the model's
  /// points of what each costs (see TrackerOptions::occluded_cost); the
  /// lower, the better the pose fits. None when no track has that id, or
  /// when that Update had no track (it then prepares nothing to score on). For
  /// evaluation: a track that drifted while its cost at the object's true
  /// pose is higher than at its estimate was not failed by its search but by
  /// its likelihood, which prefers the wrong pose.
  std::optional<float> CostAt(TrackId id, const Frame& frame, const Eigen::Vector3f& position,
                              const Eigen::Quaternionf& orientation) const;

  /// The live tracks, in seeding order.
  std::vector<TrackState> tracks() const;
  std::size_t size() const;

  struct Filter;

 private:
  TrackerOptions options_;
  std::uint32_t next_id_ = 1;
  std::uint64_t models_learnt_ = 0;
  Eigen::Vector4f table_plane_ = Eigen::Vector4f::Zero();
  std::optional<std::uint64_t> updated_sequence_;  // of the frame last given to Update (CostAt's)
  bool prepared_ = false;                          // and whether it prepared the arrays below for it
  std::vector<Filter> filters_;
  // For search_radius_px > 0 or carry_in_grip, prepared by Update: the frame's chromaticity
  // and brightness per pixel, and its points with NaN on the bare table.
  std::vector<Eigen::Vector2f> chroma_;
  std::vector<float> brightness_;
  std::vector<Eigen::Vector3f> objects_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_TRACKER_H_
