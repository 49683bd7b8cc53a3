#pragma once
// Which blocks of an unlabelled scan to label: the k disjoint blocks that best cover the scan,
// chosen from geometry and colour alone (labels are never read). Each block is described by its
// height profile (the share of its points in 8 slices of the scan's height), its density, its
// colour (mean and spread of r, g, b), the shape of its surfaces (mean and spread of the local
// geometry of data/local_geometry.h: linearity, planarity, |n_z|) and its profile above its own
// ground (the share of its points 0–0.2, 0.2–0.5, 0.5–1, 1–2, 2–4 and over 4 m above its
// 5th-percentile z: a wall and a bush of one height differ in shape, where the scan's height
// slices and the colour see no difference); descriptors are standardised per dimension. The k blocks are
// picked greedily for coverage (facility location, as in ReDAL/Annotator-style selection at a
// handful of picks): each next block is the one that most raises Σ_b max_{s∈S} sim(b, s) over
// every block b of the scan (each counts once: coverage of the scan's area), and sim = exp(−d²/σ²) with σ the median
// distance between blocks. That favours blocks typical of much of the scan and unlike the ones already taken.
//
// For a support whose points train the descriptor head (infer/site_head.h: a support of the scan's
// own points), typical blocks are not enough: the head learns only the kinds of point it is shown
// (an Oakland tile's 5 typical blocks held road, facade and cars but no tree). There the gain is
// (1 − w)·(facility location's, / B) + w·(point-type coverage's): the candidates' sampled points
// are clustered into kPointTypes types by k-means on their point descriptors
// (data/point_descriptors.h), type t (share p_t) weighs sqrt(p_t), and it counts as covered once
// the support holds a quarter of a block's points of it (min(1, Σ share / 0.25)). w =
// kTypeCoverageWeight; measured in README "Real scans". A support from another scan covers its
// types only where its descriptors are nearly the scan's (infer/site_head.h kTypesCarry: tiles of
// one street), else keeps to typical blocks: covering a forest plot's types took its clutter, which
// the other plot lacks (79.5 → 50.0 mIoU, 2026-12-25).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

enum class BlockPick { kSuggest, kRandom };
const char* block_pick_name(BlockPick pick);
BlockPick parse_block_pick(const std::string& name);  // "suggest" | "random"

/// The descriptor of each block of `blocks` (as make_blocks cut them): [B, D].
std::vector<std::vector<double>> block_descriptors(const BlockSet& blocks, const Room& room);

/// Each block's share of its sampled points in each of `types` point types: k-means of the
/// standardised point descriptors (data/point_descriptors.h, at the blocks' side) of the sampled
/// points of all the blocks: [B][types].
std::vector<std::vector<double>> block_point_types(const BlockSet& blocks, const Room& room, int types);

/// The kinds of point of the scan to be segmented, for the choice of another scan's support
/// (whose descriptors are like the scan's: infer/site_head.h kTypesCarry): the types are the
/// k-means centres of the point descriptors of the scan and of as many of the support scan's points
/// (both standardised by the scan's), each candidate's points (rows of the support scan) are typed
/// by the nearest centre, and type t weighs by its share of the scan's points, not of the support
/// scan's: tile 5 of Oakland's street holds 2% facade, the tile it labels 14%, and the support's
/// own shares left facade out of its 5 blocks (its IoU 0 on that tile). Centres of the scan's points
/// alone put a type of tile 4's cars on tile 3's facades (its 5 blocks held no car, 32.7 mIoU;
/// with both scans' points 44.7, Oakland's six tile pairs 49.6 → 54.6, 2026-12-25).
struct ScanTypes {
  std::vector<std::vector<double>> block_share;  // [B][types]: each candidate's share of its points in each type
  std::vector<double> scan_share;                // [types]: the scan's share of its points in each type
};

/// `support_descriptors`: [N_support, kDescriptorDim] of the room the candidates were cut from;
/// `scan_descriptors`: [N_scan, kDescriptorDim] of the scan, at the same block side.
ScanTypes scan_point_types(const BlockSet& candidates, const std::vector<float>& support_descriptors,
                           const std::vector<float>& scan_descriptors, int types);

/// The weight of point-type coverage in the choice of a support the descriptor head learns from.
constexpr double kTypeCoverageWeight = 0.5;
constexpr int kPointTypes = 16;

/// Indices into `blocks` of the k suggested blocks, in the order picked; Error when k is not in
/// 1..blocks.size(). `coverage` (optional) gets the covered share of the scan (facility location's)
/// after each pick. `type_weight`: w above (0: typical blocks only). `scan_types` (optional): the
/// types to cover are another scan's (scan_point_types), else the candidates' own.
std::vector<int64_t> suggest_blocks(const BlockSet& blocks, const Room& room, int k,
                                    std::vector<double>* coverage = nullptr, double type_weight = kTypeCoverageWeight,
                                    const ScanTypes* scan_types = nullptr);

/// The grid cell (bx, by) of each of the `chosen` blocks (of `blocks`, disjoint blocks cut from this
/// room): the cell whose closed span holds the block's sampled points.
std::vector<std::array<int64_t, 2>> block_cells(const Room& room, const BlockSet& blocks,
                                                const std::vector<int64_t>& chosen);

/// For each point of `room`, the position in `chosen` of the block (of `blocks`, disjoint blocks cut
/// from this room) whose closed span holds it, or -1: a block is labelled in full, not only in the
/// points sampled from it.
std::vector<int32_t> points_in_blocks(const Room& room, const BlockSet& blocks, const std::vector<int64_t>& chosen);

/// A candidate block holds at least this share of the median candidate's points: a levelled
/// tabletop is one full 1 m block beside slivers of a hundred points (mOSD learn2: 206,317 and
/// 106), which a user cannot label usefully and a random draw would otherwise take.
constexpr double kMinCandidateShare = 0.05;

/// The fewest points a candidate block holds: max(min_points, kMinCandidateShare × the median
/// point count of the grid cells that hold min_points).
int64_t candidate_min_points(const Room& room, const BlockOptions& options);

/// The disjoint blocks a support is chosen from: make_blocks with stride = block size, of blocks
/// holding candidate_min_points, their points drawn from a stream that does not follow the room's
/// name (an Oakland tile as .ply and as .xyz_label_conf was given other blocks: 51 against 34 mIoU
/// on the next tile).
BlockSet support_candidates(const Room& room, const BlockOptions& options);

}  // namespace pointmaml
