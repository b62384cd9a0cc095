// Refinement of Euclidean clusters on the decimated organized grid. Private
// to perception.
//
// Euclidean clustering (Trevor et al. 2013) joins objects that touch or stand
// on one another, which most mOSD scenes show. The refiner splits a cluster
// along the lines where two objects meet, which show in an organized cloud as
//   - concave creases: two surfaces meeting in a valley, as seen from the
//     camera (a box on a box, a can against a tin). The test is LCCP's
//     convexity criterion (Stein et al. 2014, "Object partitioning using local
//     convexity", eq. 3-4): surfaces with normals n_a, n_b at points x_a, x_b
//     are convex when (n_a - n_b) . (x_a - x_b) > 0; a concave pair whose
//     normals differ by more than the crease angle marks an edge;
//   - depth steps: one object in front of another, where the depth between
//     neighbours jumps by more than a fraction of the depth and much more than
//     the slope on either side of the step;
//   - colour edges, where the colour between neighbours changes sharply and
//     the surface also turns (texture alone never splits an object).
// The edges seldom form closed curves, so the refiner does not simply cut them:
// it takes the parts of each cluster at least `core_margin` pixels from any
// edge as markers, floods the rest of the cluster from them in order of edge
// strength (a marker-controlled watershed, Beucher & Meyer 1993), and then
// merges adjacent pieces whose shared border is mostly not an edge, and pieces
// too small to be an object into the neighbour they share most border with;
// but never two flat pieces of different colours that both lie on the table
// and touch along a border short against their outlines: two objects side by
// side, such as a knife whose tip lies against a cutting board, which meet
// where no edge shows.
#ifndef ANCHORING_PERCEPTION_SRC_REFINER_H_
#define ANCHORING_PERCEPTION_SRC_REFINER_H_

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "anchoring/core/frame.h"

namespace anchoring::perception::internal {

/// SegmenterOptions' refinement fields, converted to the decimated grid.
struct RefinerParams {
  int crease_step = 2;                  // samples from the centre to each end of a crease test
  float crease_cos = 0.94f;             // cos of the concave angle that makes an edge
  float depth_step_factor = 0.01f;      // depth step (times depth) that makes an edge
  int depth_step_span = 1;              // samples a depth step is measured across
  float colour_edge_threshold = 0.12f;  // normalised-rgb distance that, with a normal turn, makes an edge
  float colour_edge_normal_cos = 0.98f;
  int min_edge_pixels = 8;              // 8-connected edge runs shorter than this are noise
  int core_margin = 2;                  // markers are this many samples away from any edge
  float border_edge_fraction = 0.5f;    // pieces whose border is less edge than this are merged
  int min_piece_points = 375;           // grid points; smaller pieces are merged into a neighbour
  // Two objects lying side by side (SegmenterOptions::side_by_side_border):
  // the table's zero coefficients turn this off too.
  Eigen::Vector4f table = Eigen::Vector4f::Zero();  // n·p + d = height above the table
  float standing_height_m = 0.012f;
  float flat_height_m = 0.025f;
  float side_by_side_border = 0.1f;     // of the shorter outline, in links; 0 turns the rule off
  int side_by_side_points = 125;        // grid points
};

/// Links shared by two adjacent pieces, and how many of them touch an edge.
struct Border {
  int links = 0, edge_links = 0;
};
using Borders = std::map<std::pair<std::uint32_t, std::uint32_t>, Border>;

/// Buffers reused across frames.
struct RefinerScratch {
  Borders borders;
  std::vector<float> strength;        // per grid pixel: edge strength, >= 1 is an edge
  std::vector<std::uint8_t> step, near_edge, line, tmp;  // per grid pixel
  std::vector<std::uint32_t> piece;   // per grid pixel: piece id, 0 = none
  std::vector<int> stack, from;
  std::vector<std::vector<int>> buckets;
};

/// Splits the clusters in `ids` (per grid pixel: 0 = none, k = cluster k)
/// where objects meet, and writes the pieces back to `ids` (new ids, not
/// necessarily consecutive, all below the grid size). `colours` are the
/// grid's colours, row-major.
void RefineClusters(const RefinerParams& params, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                    const pcl::PointCloud<pcl::Normal>& normals, const std::vector<Rgb8>& colours,
                    std::vector<std::uint32_t>& ids, RefinerScratch& scratch);

/// SegmenterOptions' attached-part fields.
struct PartParams {
  Eigen::Vector4f table = Eigen::Vector4f::Zero();  // n·p + d = height above the table
  float gap_m = 0.03f;            // a part comes this close to its object
  float min_clearance_m = 0.03f;  // a part's lowest point is at least this high
  float rim_gap_m = 0.01f;        // the two sides of a rim come this close
  int window = 2;                 // samples searched around each pixel for the other cluster
};

/// Merges handles and similar parts back into the object they belong to.
/// Euclidean clustering cuts a handle (a mug's, a bottle's) off its body
/// wherever the sensor sees no surface joining them. A piece A of one
/// Euclidean cluster joins a piece B of another when
///   - some sample of A and some sample of B, at most `window` samples apart
///     in the image, are closer than gap_m in 3D;
///   - A does not reach down to the table (its lowest point is higher than
///     min_clearance_m): every object rests on the table or on another one;
///   - A does not rest on B either: A's lowest point is at least kBelowTopM
///     below B's highest, and A rises at most kAboveTopM above it.
/// Any two pieces that come within `window` samples in the image also join
/// when their tops are level (within kSameTopM), higher than min_clearance_m
/// (a wall, not a flat thing lying on another), and either they come from
/// different Euclidean clusters and come closer than rim_gap_m, or one
/// borders the other only along its top and the smallest circle around both
/// footprints is hardly larger than the larger one's: the inside and the outside of a cup or
/// a bowl, which the sensor cuts apart where it loses the thin rim and the
/// refinement splits at the rim's depth step. A box on a box, a can lying on a box, a
/// box beside a box, a bottle held over a mug, a hand beside a cup keep their
/// own clusters. `euclidean` holds each grid pixel's Euclidean cluster,
/// `ids` the refined pieces (both 0 = none); `ids` is rewritten.
void MergeAttachedParts(const PartParams& params, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                        const std::vector<std::uint32_t>& euclidean, std::vector<std::uint32_t>& ids);

}  // namespace anchoring::perception::internal

#endif  // ANCHORING_PERCEPTION_SRC_REFINER_H_
