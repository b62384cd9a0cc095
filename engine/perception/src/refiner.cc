#include "refiner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <utility>

namespace anchoring::perception::internal {

namespace {

constexpr int kBuckets = 64;             // flood priority levels over edge strength [0, kMaxStrength)
constexpr float kMaxStrength = 2.0f;
constexpr int kMinColourSum = 60;        // r+g+b below this: too dark for a reliable chromaticity
constexpr int kSlopeLinks = 3;           // links on each side of a depth step that give the slope
constexpr float kStepOverSlope = 3.0f;   // a step jumps this many times the slope around it
// A part's lowest point lies at least this far below its object's top, and
// its highest at most this far above (else it rests on the object).
constexpr float kBelowTopM = 0.02f;
constexpr float kAboveTopM = 0.01f;
// Two pieces whose tops are level within this may be the two sides of a rim.
constexpr float kSameTopM = 0.015f;
// Two pieces are within one outline when the circle around both is at most
// this much larger than the larger of their own.
constexpr float kOutlineToleranceM = 0.01f;
// A piece's rim is its top this deep; a piece borders another along its rim
// when this share of at least kMinRimContacts bordering samples is at it.
constexpr float kRimBandM = 0.02f;
constexpr float kRimShare = 0.8f;
constexpr int kMinRimContacts = 3;

// Two neighbours are linked, for the refiner, when they are in the same
// cluster. Not by distance: across a convex edge seen at a grazing angle (the
// lid of a can lying towards the camera) neighbours can be farther apart than
// the cluster threshold; the depth-step test below decides whether such a gap
// is an edge, by comparing it with the slope around it.
struct Grid {
  const std::vector<std::uint32_t>& ids;
  bool Linked(std::size_t p, std::size_t q) const { return ids[p] != 0 && ids[p] == ids[q]; }
};

// Chromaticity (r, g, b) / (r + g + b): unchanged by shading, so a shadow or a
// highlight is not a colour edge.
Eigen::Vector3f Chromaticity(const Rgb8& c) {
  const float sum = static_cast<float>(c.r) + c.g + c.b;
  return Eigen::Vector3f(c.r, c.g, c.b) / std::max(sum, 1.0f);
}

bool Bright(const Rgb8& c) { return c.r + c.g + c.b >= kMinColourSum; }

// Union-find over piece ids.
std::uint32_t Find(std::vector<std::uint32_t>& parent, std::uint32_t a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

// Separable square max filter of `mask` with radius r, in place (tmp is scratch).
void Dilate(std::vector<std::uint8_t>& mask, std::vector<std::uint8_t>& tmp, int w, int h, int r) {
  tmp.assign(mask.size(), 0);
  for (int j = 0; j < h; ++j) {
    const std::uint8_t* in = &mask[static_cast<std::size_t>(j) * w];
    std::uint8_t* out = &tmp[static_cast<std::size_t>(j) * w];
    for (int i = 0; i < w; ++i) {
      if (!in[i]) continue;
      for (int x = std::max(0, i - r); x <= std::min(w - 1, i + r); ++x) out[x] = 1;
    }
  }
  std::fill(mask.begin(), mask.end(), 0);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      if (!tmp[static_cast<std::size_t>(j) * w + i]) continue;
      for (int y = std::max(0, j - r); y <= std::min(h - 1, j + r); ++y) mask[static_cast<std::size_t>(y) * w + i] = 1;
    }
  }
}

}  // namespace

void RefineClusters(const RefinerParams& params, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                    const pcl::PointCloud<pcl::Normal>& normals, const std::vector<Rgb8>& colours,
                    std::vector<std::uint32_t>& ids, RefinerScratch& scratch) {
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  const Grid grid{ids};
  const int k = params.crease_step;
  const float crease_scale = 1.0f / (1.0f - params.crease_cos);
  const float colour_scale = 1.0f / (1.0f - params.colour_edge_normal_cos);

  // 1. Edge strength per pixel; >= 1 is an edge.
  std::vector<float>& strength = scratch.strength;
  strength.assign(n, 0.0f);
  // Concave creases, tested between the samples k before and k after a pixel
  // along its row and its column: the normals are smoothed over several
  // samples, so adjacent samples see only part of a crease's angle.
  // Strength (1 - cos) / (1 - cos(crease angle)) grows with the angle and is 1
  // at the crease angle. A weaker crease whose two sides differ in colour is
  // an edge too.
  auto crease = [&](std::size_t p, std::size_t a, std::size_t b) {
    if (ids[a] != ids[p] || ids[b] != ids[p]) return 0.0f;
    const pcl::Normal& na = normals[a];
    const pcl::Normal& nb = normals[b];
    if (!std::isfinite(na.normal_x) || !std::isfinite(nb.normal_x)) return 0.0f;
    const Eigen::Vector3f va = na.getNormalVector3fMap(), vb = nb.getNormalVector3fMap();
    const Eigen::Vector3f ab = cloud[a].getVector3fMap() - cloud[b].getVector3fMap();
    // LCCP (Stein et al. 2014, eq. 3): convex when (n_a - n_b) . (x_a - x_b) > 0.
    if ((va - vb).dot(ab) >= 0) return 0.0f;
    const float turn = 1.0f - va.dot(vb);
    float s = turn * crease_scale;
    if (s < 1.0f && turn * colour_scale >= 1.0f && Bright(colours[a]) && Bright(colours[b]) &&
        (Chromaticity(colours[a]) - Chromaticity(colours[b])).norm() > params.colour_edge_threshold)
      s = 1.0f;
    return s;
  };
  const std::size_t row_step = static_cast<std::size_t>(k) * w;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t p = static_cast<std::size_t>(j) * w + i;
      if (ids[p] == 0) continue;
      float s = 0.0f;
      if (i - k >= 0 && i + k < w) s = std::max(s, crease(p, p - k, p + k));
      if (j - k >= 0 && j + k < h) s = std::max(s, crease(p, p - row_step, p + row_step));
      strength[p] = s;
    }
  }
  // Depth steps from p to q, `span` samples further along a row or a column
  // (a Kinect depth edge is smeared over about two full-resolution pixels):
  // the depth jumps by more than depth_step_factor times the depth, and by
  // more than kStepOverSlope times what the mean slope over the kSlopeLinks
  // links before p and after q would give over the span. A steep but smooth
  // surface (a box top seen at a grazing angle, the far side of a convex edge)
  // has a slope as large as its jumps; Kinect's depth staircase has jumps of
  // one quantum between flat treads, which the mean evens out.
  const int span = params.depth_step_span;
  std::vector<std::uint8_t>& step = scratch.step;
  step.assign(n, 0);
  auto mean_slope = [&](std::size_t from, std::ptrdiff_t dir, int links) {
    float sum = 0.0f;
    int count = 0;
    std::size_t a = from;
    for (int l = 0; l < links; ++l) {
      const std::size_t b = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(a) + dir);
      if (!std::isfinite(cloud[b].z)) break;
      sum += std::abs(cloud[b].z - cloud[a].z);
      ++count;
      a = b;
    }
    return count == 0 ? 0.0f : sum / count;
  };
  // `before` and `after`: how many samples the row or column has before p and after q.
  auto depth_step = [&](std::size_t p, std::ptrdiff_t dir, int before, int after) {
    const std::size_t q = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(p) + span * dir);
    for (int l = 1; l <= span; ++l)
      if (!grid.Linked(p, static_cast<std::size_t>(static_cast<std::ptrdiff_t>(p) + l * dir))) return;
    const float zp = cloud[p].z, zq = cloud[q].z;
    const float jump = std::abs(zq - zp);
    const float jump_scale = params.depth_step_factor * std::min(zp, zq);
    if (jump < jump_scale) return;
    const float slope = std::max(mean_slope(p, -dir, std::min(before, kSlopeLinks)),
                                 mean_slope(q, dir, std::min(after, kSlopeLinks)));
    const float s = std::min(jump / jump_scale, jump / std::max(kStepOverSlope * span * slope, 1e-6f));
    for (int l = 0; l <= span; ++l) {
      const std::size_t r = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(p) + l * dir);
      strength[r] = std::max(strength[r], s);
      if (s >= 1.0f) step[r] = 1;
    }
  };
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t p = static_cast<std::size_t>(j) * w + i;
      if (ids[p] == 0) continue;
      if (i + span < w) depth_step(p, 1, i, w - 1 - span - i);
      if (j + span < h) depth_step(p, w, j, h - 1 - span - j);
    }
  }

  // Edges are lines; isolated specks of a few pixels are sensor noise (stereo
  // mismatches, Kinect's depth staircase on grazing surfaces). Every edge
  // pixel keeps markers apart (a row of specks may still be a faint line), but
  // only 8-connected runs of at least min_edge_pixels count as evidence when
  // two pieces are later judged separate or not: `line` marks those.
  std::vector<std::uint8_t>& near_edge = scratch.near_edge;
  std::vector<std::uint8_t>& line = scratch.line;
  line.assign(n, 0);
  for (std::size_t p = 0; p < n; ++p) line[p] = strength[p] >= 1.0f;
  {
    std::vector<int>& run = scratch.from;  // reused; the flood below reassigns it
    for (std::size_t seed = 0; seed < n; ++seed) {
      if (line[seed] != 1) continue;
      run.assign(1, static_cast<int>(seed));
      line[seed] = 2;
      for (std::size_t head = 0; head < run.size(); ++head) {
        const int p = run[head], i = p % w, j = p / w;
        for (int y = std::max(0, j - 1); y <= std::min(h - 1, j + 1); ++y)
          for (int x = std::max(0, i - 1); x <= std::min(w - 1, i + 1); ++x) {
            const std::size_t q = static_cast<std::size_t>(y) * w + x;
            if (line[q] != 1) continue;
            line[q] = 2;
            run.push_back(static_cast<int>(q));
          }
      }
      const std::uint8_t keep = static_cast<int>(run.size()) >= params.min_edge_pixels ? 3 : 4;
      for (int p : run) line[p] = keep;
    }
    for (std::size_t p = 0; p < n; ++p) line[p] = line[p] == 3;
  }
  // 2. Markers: the parts of clusters at least core_margin samples from any edge.
  near_edge.assign(n, 0);
  for (std::size_t p = 0; p < n; ++p) near_edge[p] = strength[p] >= 1.0f;
  Dilate(near_edge, scratch.tmp, w, h, params.core_margin);
  std::vector<std::uint32_t>& piece = scratch.piece;
  piece.assign(n, 0);
  std::vector<int>& stack = scratch.stack;
  std::uint32_t pieces = 0;
  auto for_each_linked_neighbour = [&](std::size_t p, auto&& visit) {
    const int i = static_cast<int>(p % w), j = static_cast<int>(p / w);
    if (i > 0 && grid.Linked(p, p - 1)) visit(p - 1);
    if (i + 1 < w && grid.Linked(p, p + 1)) visit(p + 1);
    if (j > 0 && grid.Linked(p, p - w)) visit(p - w);
    if (j + 1 < h && grid.Linked(p, p + w)) visit(p + w);
  };
  auto fill = [&](std::size_t seed, bool cores_only) {
    piece[seed] = ++pieces;
    stack.assign(1, static_cast<int>(seed));
    while (!stack.empty()) {
      const std::size_t p = static_cast<std::size_t>(stack.back());
      stack.pop_back();
      for_each_linked_neighbour(p, [&](std::size_t q) {
        if (piece[q] != 0 || (cores_only && near_edge[q])) return;
        piece[q] = pieces;
        stack.push_back(static_cast<int>(q));
      });
    }
  };
  for (std::size_t p = 0; p < n; ++p)
    if (ids[p] != 0 && !near_edge[p] && piece[p] == 0) fill(p, true);

  // 3. Flood the rest of each cluster from the markers, weakest edges first.
  auto& buckets = scratch.buckets;
  buckets.resize(kBuckets);
  for (auto& b : buckets) b.clear();
  // Depth steps are crossed last. A step is sharp, while a crease found from
  // smoothed normals is a band a few samples wide, and next to a step the
  // smoothing window straddles both surfaces and makes a false crease beside
  // it; where both are present, the step is where the objects part.
  auto bucket_of = [&](std::size_t p) {
    if (step[p]) return kBuckets - 1;
    return std::min(kBuckets - 2, static_cast<int>(strength[p] * (kBuckets / kMaxStrength)));
  };
  // A queue entry is a pixel; its label is that of the labelled neighbour that
  // queued it, kept in `from` (one slot per pixel, last writer wins, which is
  // fine: any labelled neighbour is an acceptable parent).
  std::vector<int>& from = scratch.from;
  from.assign(n, -1);
  for (std::size_t p = 0; p < n; ++p) {
    if (piece[p] == 0) continue;
    for_each_linked_neighbour(p, [&](std::size_t q) {
      if (piece[q] != 0 || from[q] >= 0) return;
      from[q] = static_cast<int>(p);
      buckets[bucket_of(q)].push_back(static_cast<int>(q));
    });
  }
  for (int b = 0; b < kBuckets; ++b) {
    for (std::size_t head = 0; head < buckets[b].size(); ++head) {
      const std::size_t q = static_cast<std::size_t>(buckets[b][head]);
      if (piece[q] != 0) continue;
      piece[q] = piece[static_cast<std::size_t>(from[q])];
      for_each_linked_neighbour(q, [&](std::size_t r) {
        if (piece[r] != 0 || from[r] >= 0) return;
        from[r] = static_cast<int>(q);
        buckets[std::max(b, bucket_of(r))].push_back(static_cast<int>(r));
      });
    }
  }
  // Whatever no marker reached (a cluster that is all edge) is one piece per
  // linked component.
  for (std::size_t p = 0; p < n; ++p)
    if (ids[p] != 0 && piece[p] == 0) fill(p, false);

  // 4. Merge pieces. Border statistics per pair of adjacent pieces: how many
  // links they share and how many of those touch an edge pixel.
  std::vector<int> size(pieces + 1, 0);
  for (std::size_t p = 0; p < n; ++p) size[piece[p]] += piece[p] != 0;
  Borders& borders = scratch.borders;
  borders.clear();
  auto count = [&](std::size_t p, std::size_t q) {
    if (piece[p] == piece[q] || !grid.Linked(p, q)) return;
    Border& border = borders[std::minmax(piece[p], piece[q])];
    ++border.links;
    border.edge_links += line[p] || line[q];
  };
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t p = static_cast<std::size_t>(j) * w + i;
      if (piece[p] == 0) continue;
      if (i + 1 < w) count(p, p + 1);
      if (j + 1 < h) count(p, p + w);
    }
  }
  // Per piece: its lowest point above the table, the sum of its points'
  // heights (for their mean), its outline (links from it to anything else:
  // another piece, the background, the image's edge), and the sum of its
  // bright points' chromaticities (for their mean colour).
  const bool rule_on = params.table.head<3>().squaredNorm() > 0 && params.side_by_side_border > 0;
  std::vector<float> low(pieces + 1, std::numeric_limits<float>::max());
  std::vector<float> height_sum(pieces + 1, 0.0f);
  std::vector<int> outline(pieces + 1, 0);
  std::vector<Eigen::Vector3f> chroma_sum(pieces + 1, Eigen::Vector3f::Zero());  // of its bright points
  std::vector<int> bright(pieces + 1, 0);
  if (rule_on) {
    const Eigen::Vector3f normal = params.table.head<3>();
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i < w; ++i) {
        const std::size_t p = static_cast<std::size_t>(j) * w + i;
        const std::uint32_t a = piece[p];
        if (a == 0) continue;
        const float height = normal.dot(cloud[p].getVector3fMap()) + params.table[3];
        low[a] = std::min(low[a], height);
        height_sum[a] += height;
        if (Bright(colours[p])) {
          chroma_sum[a] += Chromaticity(colours[p]);
          ++bright[a];
        }
        outline[a] += (i == 0 || piece[p - 1] != a) + (i + 1 == w || piece[p + 1] != a) +
                      (j == 0 || piece[p - w] != a) + (j + 1 == h || piece[p + w] != a);
      }
    }
  }
  // Two objects lying side by side on the table, touching at a point (a
  // knife whose tip lies against the cutting board): both lie flat on the
  // table, their shared border is short against the shorter of their
  // outlines, and the mean chromaticities of their bright points differ by
  // more than a colour edge (SegmenterOptions::side_by_side_border). Not the
  // two ends of one object joined by a neck (a spoon's bowl and handle):
  // those are of one colour. Such pieces are not merged here, however little
  // of that border is an edge (issue 4, 2026-12-25: on slice seeds 10, 12
  // and 24 the knife lay so against the board, its 1,100 points were merged
  // into the board's piece as too small, and it had no track of its own
  // until the hand took it with the fist).
  auto side_by_side = [&](std::uint32_t a, std::uint32_t b, const Border& border) {
    return rule_on && std::min(size[a], size[b]) >= params.side_by_side_points &&
           low[a] < params.standing_height_m && low[b] < params.standing_height_m &&
           height_sum[a] < params.flat_height_m * size[a] && height_sum[b] < params.flat_height_m * size[b] &&
           border.links < params.side_by_side_border * std::min(outline[a], outline[b]) &&
           bright[a] > 0 && bright[b] > 0 &&
           (chroma_sum[a] / bright[a] - chroma_sum[b] / bright[b]).norm() > params.colour_edge_threshold;
  };
  std::vector<std::uint32_t> parent(pieces + 1);
  std::iota(parent.begin(), parent.end(), 0u);
  // Merges b into a and folds b's borders into a's.
  auto unite = [&](std::uint32_t a, std::uint32_t b) {
    const auto shared = borders.find(std::minmax(a, b));
    outline[a] += outline[b] - (shared == borders.end() ? 0 : 2 * shared->second.links);
    low[a] = std::min(low[a], low[b]);
    height_sum[a] += height_sum[b];
    chroma_sum[a] += chroma_sum[b];
    bright[a] += bright[b];
    parent[b] = a;
    size[a] += size[b];
    Borders merged;
    for (const auto& [pair, border] : borders) {
      const std::uint32_t x = Find(parent, pair.first), y = Find(parent, pair.second);
      if (x == y) continue;
      Border& m = merged[std::minmax(x, y)];
      m.links += border.links;
      m.edge_links += border.edge_links;
    }
    borders.swap(merged);
  };
  // Pieces too small to be an object join, smallest first, the neighbour they
  // are most smoothly connected to (most border links that are not edges, then
  // most links), until none is left or none has a neighbour. Done before the
  // border test below, so that a sliver along an edge cannot chain two objects.
  // A small piece whose every neighbour lies side by side with it stays as
  // it is (`alone`), until a merge changes the pieces around it.
  std::vector<bool> alone(pieces + 1, false);
  for (;;) {
    std::uint32_t smallest = 0;
    for (const auto& [pair, border] : borders)
      for (std::uint32_t r : {pair.first, pair.second})
        if (size[r] < params.min_piece_points && !alone[r] &&
            (smallest == 0 || size[r] < size[smallest] || (size[r] == size[smallest] && r < smallest)))
          smallest = r;
    if (smallest == 0) break;
    std::uint32_t best = 0;
    std::pair<int, int> best_score{-1, -1};
    for (const auto& [pair, border] : borders) {
      if (pair.first != smallest && pair.second != smallest) continue;
      if (side_by_side(pair.first, pair.second, border)) continue;
      const std::pair<int, int> score{border.links - border.edge_links, border.links};
      if (score > best_score) {
        best_score = score;
        best = pair.first == smallest ? pair.second : pair.first;
      }
    }
    if (best == 0) {
      alone[smallest] = true;
    } else {
      unite(best, smallest);
      std::fill(alone.begin(), alone.end(), false);
    }
  }
  // Pieces that a line of edges does not really separate (less than
  // border_edge_fraction of their shared border is edge) belong together.
  for (bool merged = true; merged;) {
    merged = false;
    for (const auto& [pair, border] : borders) {
      if (border.edge_links >= params.border_edge_fraction * border.links) continue;
      if (side_by_side(pair.first, pair.second, border)) continue;
      if (size[pair.first] >= size[pair.second]) unite(pair.first, pair.second);
      else unite(pair.second, pair.first);
      merged = true;
      break;
    }
  }
  for (std::size_t p = 0; p < n; ++p) ids[p] = piece[p] == 0 ? 0 : Find(parent, piece[p]);
}

void MergeAttachedParts(const PartParams& params, const pcl::PointCloud<pcl::PointXYZ>& cloud,
                        const std::vector<std::uint32_t>& euclidean, std::vector<std::uint32_t>& ids) {
  const int w = static_cast<int>(cloud.width), h = static_cast<int>(cloud.height);
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::uint32_t max_id = 0;
  for (std::uint32_t id : ids) max_id = std::max(max_id, id);
  if (max_id < 2) return;
  // The table frame's in-plane axes, for footprints: any two orthonormal
  // directions in the plane will do.
  const Eigen::Vector3f normal = params.table.head<3>();
  const Eigen::Vector3f x_axis = normal.unitOrthogonal(), y_axis = normal.cross(x_axis);
  struct Stats {
    float low = std::numeric_limits<float>::max(), high = std::numeric_limits<float>::lowest();
    std::vector<cv::Point2f> footprint;
    bool circle_done = false;
    cv::Point2f center;
    float radius = 0;
  };
  std::vector<Stats> stats(max_id + 1);
  for (std::size_t p = 0; p < n; ++p) {
    if (ids[p] == 0) continue;
    const Eigen::Vector3f point = cloud[p].getVector3fMap();
    const float height = normal.dot(point) + params.table[3];
    Stats& st = stats[ids[p]];
    st.low = std::min(st.low, height);
    st.high = std::max(st.high, height);
    st.footprint.emplace_back(point.dot(x_axis), point.dot(y_axis));
  }
  // For every pair of pieces whose samples come within `window` of each other
  // in the image: their closest approach in 3D (if under gap_m), whether they
  // come from different Euclidean clusters, and for each of the two how many
  // of its samples border the other, and how many of those are at its rim (its
  // top kRimBandM).
  struct Contact {
    float dist2 = std::numeric_limits<float>::max();
    bool apart = false;
    int touching[2] = {0, 0}, at_rim[2] = {0, 0};  // [0]: the pair's first id, [1]: its second
  };
  std::map<std::pair<std::uint32_t, std::uint32_t>, Contact> contacts;
  const float gap2 = params.gap_m * params.gap_m;
  const int r = params.window;
  std::vector<std::uint32_t> seen;
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const std::size_t p = static_cast<std::size_t>(j) * w + i;
      const std::uint32_t a = ids[p];
      if (a == 0) continue;
      const bool p_at_rim = normal.dot(cloud[p].getVector3fMap()) + params.table[3] >= stats[a].high - kRimBandM;
      seen.clear();
      for (int y = std::max(0, j - r); y <= std::min(h - 1, j + r); ++y) {
        for (int x = std::max(0, i - r); x <= std::min(w - 1, i + r); ++x) {
          const std::size_t q = static_cast<std::size_t>(y) * w + x;
          const std::uint32_t b = ids[q];
          if (b == 0 || b == a) continue;
          Contact& c = contacts[std::minmax(a, b)];
          c.apart = euclidean[p] != euclidean[q];
          // Each pair of samples is met twice; the distance needs it once.
          if (q > p) c.dist2 = std::min(c.dist2, (cloud[p].getVector3fMap() - cloud[q].getVector3fMap()).squaredNorm());
          if (std::find(seen.begin(), seen.end(), b) != seen.end()) continue;
          seen.push_back(b);
          const int side = a < b ? 0 : 1;
          ++c.touching[side];
          c.at_rim[side] += p_at_rim;
        }
      }
    }
  }
  std::vector<std::uint32_t> parent(max_id + 1);
  std::iota(parent.begin(), parent.end(), 0u);
  auto part_of = [&](std::uint32_t a, std::uint32_t b) {
    const Stats& pa = stats[a];
    const Stats& pb = stats[b];
    return pa.low > params.min_clearance_m && pa.low < pb.high - kBelowTopM && pa.high < pb.high + kAboveTopM;
  };
  // The radius of the smallest circle around a piece's footprint.
  auto radius = [&](std::uint32_t a) {
    Stats& st = stats[a];
    if (!st.circle_done) {
      cv::minEnclosingCircle(st.footprint, st.center, st.radius);
      st.circle_done = true;
    }
    return st.radius;
  };
  // Together, A and B fit in a circle hardly larger than the larger of theirs:
  // one lies within the round outline of the other, as the inside of a cup
  // within its wall (whichever of the two the camera sees more of); two boxes
  // side by side need a larger circle than either.
  std::vector<cv::Point2f> both;
  auto one_outline = [&](std::uint32_t a, std::uint32_t b) {
    both.assign(stats[a].footprint.begin(), stats[a].footprint.end());
    both.insert(both.end(), stats[b].footprint.begin(), stats[b].footprint.end());
    cv::Point2f center;
    float r = 0;
    cv::minEnclosingCircle(both, center, r);
    return r <= std::max(radius(a), radius(b)) + kOutlineToleranceM;
  };
  const float rim_gap2 = params.rim_gap_m * params.rim_gap_m;
  for (const auto& [pair, c] : contacts) {
    const auto [a, b] = pair;
    const bool level = std::abs(stats[a].high - stats[b].high) < kSameTopM;
    const bool walled = std::min(stats[a].high, stats[b].high) > params.min_clearance_m;
    // One piece borders the other along its rim: what it touches of the other
    // is at its top, as a cup's front wall meets the inside seen above it.
    auto along_rim = [&](int side) {
      return c.touching[side] >= kMinRimContacts && c.at_rim[side] >= kRimShare * c.touching[side];
    };
    // The inside of a cup or a bowl and its outside: level at the top, and
    // either cut apart where the sensor lost the thin rim (nearly touching,
    // from different Euclidean clusters), or met along one's rim and within
    // one outline (the refinement split them at the rim's depth step).
    const bool rim = level && walled &&
                     ((c.apart && c.dist2 < rim_gap2) || ((along_rim(0) || along_rim(1)) && one_outline(a, b)));
    const bool close = c.apart && c.dist2 < gap2;
    if (rim || (close && part_of(a, b))) parent[Find(parent, a)] = Find(parent, b);
    else if (close && part_of(b, a)) parent[Find(parent, b)] = Find(parent, a);
  }
  for (std::uint32_t& id : ids)
    if (id != 0) id = Find(parent, id);
}

}  // namespace anchoring::perception::internal
