#pragma once
// The descriptor head of a site: a classifier on hand-made point descriptors
// (data/point_descriptors.h, data/descriptor_classifier.h) trained on every labelled point inside
// the support blocks when they are the scan's own or another scan's whose descriptors carry, else
// on the scan's points that the adapted network labels confidently; a softmax regression, or
// Extra-Trees on another scan's support (head_model). Its probabilities are fused with the
// adapted network's when the scan is segmented. Measured on the real scans (README "Real scans").
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pointmaml/data/block_set.h"
#include "pointmaml/data/descriptor_classifier.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/room.h"

namespace pointmaml {

struct Segmentation;  // infer/segmenter.h

/// `--head-weight auto`: the head's fusion weight (0: the network alone, 1: the head alone).
/// Measured on the real scans (README "Real scans").
constexpr double kHeadWeight = 0.7;
/// ... and that of the Extra-Trees head of another scan's support (head_model): measured
/// 2026-12-25 on Oakland's tile pairs (0.7: 44.4, 0.85: 47.0, 1: 48.4 mIoU) and the forest plots
/// (0.7: 85.1 / 61.3, 0.85: 81.0 / 61.4, 1: 64.5 / 60.8).
constexpr double kHeadWeightAnotherScan = 0.85;
/// A negative weight: auto.
constexpr double kHeadWeightAuto = -1.0;
constexpr double kHeadWeightByDefault = kHeadWeightAuto;
/// The weight `requested` (kHeadWeightAuto or 0..1) comes to; `another_scan`: the head of another
/// scan's support (head_model).
double head_weight_for(double requested, bool another_scan = false);

/// "auto" → kHeadWeightAuto, or a number in 0..1; Error otherwise.
double parse_head_weight(const std::string& text);

/// The descriptor head's model: Extra-Trees (data/extra_trees.h) where it learns another scan's
/// support (`another_scan`: one whose descriptors carry, kDescriptorsCarry), the logistic
/// regression where it learns the scan's own support or the scan's confidently labelled points.
/// Measured 2026-12-25 (README "Real scans"): on another scan's support the trees gained on the
/// forest plots (58.0 → 61.3, 79.5 → 85.1 mIoU), on the scan's own support and on mOSD's confident
/// points they lost (Oakland's own tiles 54.1 → 51.1, mOSD 96.1 → 91.8). With the blocks of
/// both scans' point types at the sparse tile's side (data/block_choice.h, data/blocks.h), Oakland's
/// six tile pairs: trees at 0.85 54.6, the softmax regression at 0.85 53.3, at 0.7 52.7.
DescriptorModel head_model(bool another_scan);
/// The options the head is trained with (train_site_head, train_scan_head).
DescriptorClassifierOptions head_classifier_options(uint64_t seed, bool another_scan);

/// Trains the head on the points of `room` inside the `support` blocks cut from it (their labels,
/// in the room's class names, mapped to `head_classes` by name; points of other classes unused).
/// descriptors: point_descriptors(room) at the blocks' side. `another_scan`: the room is another
/// scan than the one segmented (head_model).
DescriptorClassifier train_site_head(const Room& room, const std::vector<float>& descriptors, const BlockSet& support,
                                     const std::vector<std::string>& head_classes, uint64_t seed,
                                     bool another_scan = false);

/// For each point of `support`, the row of `scan` at the same place (within 1 mm), or -1: a support
/// file written by the label page holds the scan's own points.
std::vector<int64_t> same_points(const Room& support, const Room& scan);

/// Whether a support is the scan's own points: at least 90% of `at` (same_points) found.
bool support_is_the_scans(const std::vector<int64_t>& at);
/// Whether such a support is a part of the scan (painted blocks: under 90% of its points) rather
/// than the scan itself, labelled.
bool support_is_a_part(const std::vector<int64_t>& at, const Room& scan);

/// The scan with the labels of a support of its own points (`at`: same_points(support, scan)):
/// each support point's label at its row, every other point labelled past the support's classes
/// (their count: ignored by the adaptation and the head); the support's class names.
Room scan_with_support_labels(const Room& scan, const Room& support, const std::vector<int64_t>& at);

/// How a support file is read (segment/adapt --support-format, --support-label-column, and a
/// text support's --class-map).
struct SupportRead {
  CloudReadOptions cloud;
  std::string class_map;  // applied after reading when not empty
};

/// Reads a support file as `how` says (levelling is the caller's).
Room read_support_file(const std::string& path, const SupportRead& how);

/// The support of `segment --support PATH` as a labelled scan (for the descriptor head and the
/// scoring), and where its points are in the scan; empty for a block file (.h5) or no path. The
/// scan was levelled by `scan_levelling` (data/levelling.h): a support of the scan's own points is
/// turned the same way (its points land on the scan's, to the bit), another scan is levelled by
/// its own dominant plane (`up`).
struct SupportScan {
  Room room;
  std::vector<int64_t> at;  // same_points(room, scan)
};
SupportScan support_scan(const std::string& path, const Room& scan, const Levelling& scan_levelling, UpAxis up,
                         const SupportRead& how = {});
/// support_scan's levelling of a support already read: turned by `scan_levelling` when its points
/// are then the scan's, else levelled by its own plane (`up`; `what` names it in the log line).
/// Returns same_points(support, scan) of the result.
std::vector<int64_t> level_as_scan(Room& support, const Room& scan, const Levelling& scan_levelling, UpAxis up,
                                   const std::string& what);

/// The points of `scan` the user labelled, left out of its score: every point of the `support`
/// blocks when the support is the scan's file itself (`same_file`), or the support's points when
/// they are the scan's own (a support written by `pointmaml label`); else none (empty).
std::vector<uint8_t> user_labelled(const Room& scan, const BlockSet& support, const SupportScan& s, bool same_file);

/// Another scan's point descriptors carry to this scan when a logistic regression on them tells the
/// two scans' points apart at a balanced accuracy under this (data/descriptor_classifier.h
/// descriptor_separability; measured 2026-12-25: Oakland's tiles of one street 0.61–0.66, the two
/// forest plots 0.90, mOSD's tabletop scenes 0.999–1.000; a head trained on the support's points
/// gained on the first two sets and lost on the third, README "Real scans").
constexpr double kDescriptorsCarry = 0.95;

/// Whether a head trained on another scan's support points is used on this scan: the two scans'
/// descriptors ([N, kDescriptorDim] each) are alike (separability under kDescriptorsCarry).
/// `separability` (optional) gets the measured balanced accuracy.
bool descriptors_carry(const std::vector<float>& support_descriptors, const std::vector<float>& scan_descriptors,
                       double* separability = nullptr);

/// Another scan's support whose descriptors are told from the scan's at a balanced accuracy under
/// this is a stand-in for the scan's own points when its blocks are suggested: they cover its point
/// types as a support of the scan's own does (data/block_choice.h type_weight). Measured
/// 2026-12-25 (README "Real scans"): Oakland's tile pairs (0.61–0.67) gained on every pair, 38.1 →
/// 44.0 mIoU (5 draws); the forest plots (0.90) lost (a plot's clutter blocks, a class the other plot lacks:
/// 79.5 → 50.0).
constexpr double kTypesCarry = 0.8;

/// The weight of point-type coverage in the choice of a support's blocks: kTypeCoverageWeight for a
/// support of the scan's own points (`own`) or another scan whose `separability` (≥ 0: measured)
/// is under kTypesCarry, else 0 (typical blocks only).
double support_type_weight(bool own, double separability);

/// The point descriptors of a scan and of another scan's support at one block side, and how well
/// a logistic regression tells the two apart: computed once for the choice of the support's blocks
/// and for the head.
struct SiteDescriptors {
  double block_size = 0;             // the side they are at (0: none yet)
  std::vector<float> scan, support;  // [N, kDescriptorDim]; support: another scan's (else empty)
  double separability = -1;          // descriptor_separability of the two, else -1
};

/// Fills `d` with the descriptors of `scan` and of `support` (none for an empty one) at
/// `block_size` and their separability, unless it already holds them at that side. False (d
/// untouched, `why` says so) when they would need more than half of the available memory.
bool describe_site(const Room& scan, const Room& support, double block_size, int threads, SiteDescriptors& d,
                   std::string* why = nullptr);

/// The head of `segment --support` (and pointmaml.segment): `support` is the labelled scan the
/// support blocks were cut from (their point_index rows are its rows), `at` its same_points in the
/// scan. When the support's points are the scan's own (support_is_the_scans) the head is trained
/// on the scan's descriptors at the support's labelled points. When the support is another scan,
/// it is trained on that scan's descriptors at the support's labelled points where the two scans'
/// descriptors are alike (descriptors_carry: tiles of one street, two forest plots), else (a
/// tabletop scene to another: they are told apart at 100%) on the scan's own points that the
/// adapted network labels confidently (`on_scan`: segment_with_head does that after a first
/// sweep). `line` says what was done.
struct SegmentHead {
  DescriptorClassifier head;
  std::vector<float> scan_descriptors;  // [N, kDescriptorDim] of the scan
  double weight = 0;                    // 0: no head
  bool on_scan = false;                 // to be trained on the scan's confident points
  double separability = -1;             // another scan's support: descriptors_carry's measure (else -1)
  std::string line;
};
/// `described` (optional): the descriptors load_support computed for the choice of the blocks
/// (SupportOptions::descriptors), reused and then moved from.
SegmentHead segment_head(const Room& scan, const Room& support, const std::vector<int64_t>& at, const BlockSet& blocks,
                         const std::vector<std::string>& head_classes, double requested, double block_size, int threads,
                         uint64_t seed, SiteDescriptors* described = nullptr);

/// The head trained on a scan's own points: those of `first` (the adapted network's labels, head
/// indices 0..classes-1) kept by self-training's rule (infer/self_train.h confident_mask: confidence
/// above 0.7, or the top 30% of the points of their predicted class), labelled with the prediction,
/// at their `descriptors` ([N, kDescriptorDim]).
DescriptorClassifier train_scan_head(const std::vector<float>& descriptors, const Segmentation& first, int classes,
                                     uint64_t seed);

/// A sweep of the network over the scan with the given SegmentOptions::adjust_point (empty: none).
/// `again`: the second sweep of a head trained on the scan's confident points, which the first
/// sweep labelled with the label-shift correction (infer/label_shift.h segment_sweep applies the
/// first sweep's estimate and estimates nothing again; a second estimate on the fused
/// probabilities counted the shift twice: a ScanNet room from a synthetic office's support, 24%
/// clutter after the first correction, 76% after a second).
using HeadSweep = std::function<Segmentation(const std::function<void(int64_t, float*)>& adjust, bool again)>;

/// The scan segmented by `sweep` with the head fused: one sweep when its weight is 0 or it is
/// trained (on the support's points); with `on_scan` a first sweep without it labels the scan, the
/// head is trained on its confident points (train_scan_head), and a second sweep fuses it.
Segmentation segment_with_head(SegmentHead& head, int classes, const HeadSweep& sweep, uint64_t seed);

/// A SegmentOptions::adjust_point that fuses the head's probabilities of each point (descriptors:
/// of the scan being segmented) into the network's with weight w. The head and the descriptors
/// must outlive the segmentation.
std::function<void(int64_t, float*)> fuse_with_head(const DescriptorClassifier& head,
                                                    const std::vector<float>& descriptors, float w);

}  // namespace pointmaml
