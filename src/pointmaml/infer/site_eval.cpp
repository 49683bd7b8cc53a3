#include "pointmaml/infer/site_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/block_features.h"
#include "pointmaml/data/point_descriptors.h"
#include "pointmaml/infer/label_shift.h"

namespace pointmaml {
namespace {

Room subset(const Room& room, const std::vector<uint8_t>& keep) {
  Room r;
  r.name = room.name;
  r.origin = room.origin;
  r.class_names = room.class_names;
  for (int64_t i = 0; i < room.size(); ++i) {
    if (!keep[static_cast<size_t>(i)]) continue;
    r.xyz.insert(r.xyz.end(), room.xyz.begin() + 3 * i, room.xyz.begin() + 3 * i + 3);
    if (room.has_rgb()) r.rgb.insert(r.rgb.end(), room.rgb.begin() + 3 * i, room.rgb.begin() + 3 * i + 3);
    if (room.has_label()) r.label.push_back(room.label[static_cast<size_t>(i)]);
  }
  return r;
}

struct Score {
  double miou = 0, oacc = 0;
  std::vector<double> iou;  // per class
  double shift_moved = 0;   // ½ Σ|π_t − π_s| of the label-shift estimate (0: no correction)
};

// `unscored` (empty: none): points segmented but not scored (the support's own blocks).
// `head`: the descriptor head fused (segment_with_head; weight 0: none). `others`: the ensemble's
// other networks (SegmentOptions::ensemble).
Score score(const Checkpoint& adapted, const EnsembleMembers& others, const Room& target,
            const std::vector<uint8_t>& unscored, const SegmentOptions& so, NormStats norm_stats, bool label_shift,
            int classes, SegmentHead& head, uint64_t seed, const at::Device& device) {
  SegmentOptions o = so;
  o.features = parse_feature_mode(json_value(adapted.features, "mode", std::string("pointnet")));
  o.progress = false;
  const Params params = adapted.params().to(device);
  others.add_to(o);
  Params running;
  if (normalisation_stats(adapted, norm_stats, running)) {
    running = running.to(device);
    o.use_running_stats = true;
  }
  const std::vector<double> shares = label_shift ? adapted_class_shares(adapted) : std::vector<double>();
  LabelShift ls;
  const HeadSweep sweep = [&](const std::function<void(int64_t, float*)>& adjust, bool again) {
    return segment_sweep(target, params, adapted.arch, &running, o, shares, adjust, again, ls, device);
  };
  const Segmentation s = segment_with_head(head, static_cast<int>(adapted.class_names.size()), sweep, seed);
  const std::vector<int32_t> to_class =
      head_to_class_ids(adapted.class_names, target.class_names.empty() ? s3dis_class_names() : target.class_names);
  ConfusionMatrix cm(classes);
  for (size_t i = 0; i < s.label.size(); ++i) {
    if (!unscored.empty() && unscored[i]) continue;
    const int32_t p = to_class[static_cast<size_t>(s.label[i])];
    cm.add(p < classes ? p : classes - 1, target.label[i]);
  }
  Score out{cm.miou(), cm.oacc(), {}};
  for (int c = 0; c < classes; ++c) out.iou.push_back(cm.iou(c));
  for (size_t c = 0; c < ls.target.size() && c < ls.source.size(); ++c)
    out.shift_moved += 0.5 * std::abs(ls.target[c] - ls.source[c]);
  return out;
}

// How many classes the support blocks hold (the scan's labels are read for this report only).
int classes_in(const BlockSet& blocks, int classes) {
  std::vector<uint8_t> seen(static_cast<size_t>(classes), 0);
  for (uint8_t l : blocks.label)
    if (l < classes) seen[l] = 1;
  return static_cast<int>(std::count(seen.begin(), seen.end(), 1));
}

// Checkerboard of `square` m squares over the scan: black squares give the support, white ones are
// scored (`black` and `white` say which points each holds).
void checkerboard(const Room& scan, double square, Room& support, Room& target, std::vector<uint8_t>& black,
                  std::vector<uint8_t>& white) {
  const RoomFrame f = room_frame(scan);
  black.assign(static_cast<size_t>(scan.size()), 0);
  for (int64_t i = 0; i < scan.size(); ++i) {
    const int64_t qx = static_cast<int64_t>(std::floor((scan.xyz[static_cast<size_t>(3 * i)] - f.lo[0]) / square));
    const int64_t qy = static_cast<int64_t>(std::floor((scan.xyz[static_cast<size_t>(3 * i + 1)] - f.lo[1]) / square));
    black[static_cast<size_t>(i)] = ((qx + qy) % 2) == 0;
  }
  white.resize(black.size());
  for (size_t i = 0; i < black.size(); ++i) white[i] = !black[i];
  support = subset(scan, black);
  target = subset(scan, white);
}

// The rows of `d` ([N, kDescriptorDim]) whose `keep` is set, in order.
std::vector<float> rows_of(const std::vector<float>& d, const std::vector<uint8_t>& keep) {
  std::vector<float> out;
  for (size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) out.insert(out.end(), d.begin() + i * kDescriptorDim, d.begin() + (i + 1) * kDescriptorDim);
  return out;
}

// mIoU of always predicting the target's most frequent class: the floor a model must beat.
double constant_miou(const Room& target, int classes) {
  std::vector<int64_t> count(static_cast<size_t>(classes), 0);
  for (int32_t l : target.label) ++count[static_cast<size_t>(l)];
  const auto present = std::count_if(count.begin(), count.end(), [](int64_t c) { return c > 0; });
  const int64_t top_count = *std::max_element(count.begin(), count.end());
  return static_cast<double>(top_count) / static_cast<double>(std::max<int64_t>(1, target.size())) /
         static_cast<double>(std::max<std::ptrdiff_t>(1, present));
}

}  // namespace

SiteEvalResult evaluate_site(const Checkpoint& prior, const Room& target_in, const Room* support_in,
                             const SiteEvalOptions& o, const at::Device& device) {
  PM_CHECK(target_in.has_label(), target_in.name, ": expected a labelled scan to score, got one without labels");
  PM_CHECK(o.draws >= 2, "site evaluation: expected at least 2 support draws, got ", o.draws);
  PM_CHECK(o.ensemble >= 1 && o.ensemble <= 16, "site evaluation: expected an ensemble of 1 to 16 networks, got ",
           o.ensemble);
  PM_CHECK(o.square >= 0, "site evaluation: expected a checkerboard square >= 0 m, got ", o.square);
  Room target = target_in, support;
  std::vector<uint8_t> black, white;
  const bool self_support = support_in == nullptr && o.square == 0;
  if (support_in != nullptr) {
    support = *support_in;
  } else if (self_support) {
    support = target_in;
  } else {
    checkerboard(target_in, o.square, support, target, black, white);
  }
  int top = 0;
  for (int32_t l : target.label) top = std::max(top, l);
  for (int32_t l : support.label) top = std::max(top, l);
  SiteEvalResult res;
  res.classes = !target.class_names.empty() ? std::max(top + 1, static_cast<int>(target.class_names.size()))
                                            : std::max(top + 1, static_cast<int>(prior.class_names.size()));
  res.support_points = support.size();
  res.scored_points = target.size();
  res.constant_miou = constant_miou(target, res.classes);
  const std::vector<std::string>& names = !target.class_names.empty() ? target.class_names : prior.class_names;
  res.class_share.assign(static_cast<size_t>(res.classes), 0.0);
  for (int32_t l : target.label) res.class_share[static_cast<size_t>(l)] += 1.0 / static_cast<double>(target.size());
  for (int c = 0; c < res.classes; ++c)
    res.class_names.push_back(c < static_cast<int>(names.size()) ? names[static_cast<size_t>(c)] : cat("class ", c));
  BlockOptions bo;
  bo.points = json_value(prior.features, "points", bo.points);
  bo.block_size = o.block_size;
  if (bo.block_size <= 0) {
    std::string why;
    bo.block_size = block_size_for_scans(support, target, json_value(prior.features, "block_size", 1.0), &why);
    if (!why.empty()) log::info("site evaluation: {}", why);
  }
  bo.features = parse_feature_mode(json_value(prior.features, "mode", std::string("pointnet")));
  bo.min_points = std::min(bo.min_points, std::max(10, bo.points / 8));
  // Each draw cuts the same support scan and segments the same target: their local geometry
  // (geometry features) is computed once.
  std::vector<float> support_geometry, target_geometry;
  bo.geometry_cache = &support_geometry;
  SegmentOptions seg = o.segment;
  seg.geometry_cache = &target_geometry;
  if (seg.points <= 0) seg.points = bo.points;
  seg.block_size = seg.stride = bo.block_size;
  seg.features = bo.features;
  seg.progress = false;
  // The descriptor head (infer/site_head.h): trained on the support's points when the support is
  // cut from the scored scan, or is another scan whose descriptors carry to it (descriptors_carry),
  // else on the scored scan's confident points (segment_with_head); its descriptors at the blocks'
  // side. On a checkerboard they are the whole scan's, so that the squares' edges cut no
  // neighbourhood.
  double weight = head_weight_for(o.head_weight);
  SegmentHead head;
  std::vector<float> black_descriptors;                                // a checkerboard's support squares'
  const std::vector<float>* support_descriptors = &black_descriptors;  // what the head learns from
  SiteDescriptors described;    // another scan: the two scans' descriptors, for its blocks and the head
  if (support_in != nullptr) {  // another scan: its own descriptors where they carry
    std::string why;
    PM_CHECK(describe_site(target, support, bo.block_size, 0, described, &why), "site evaluation: ", why);
    res.separability = described.separability;
    const bool carry = described.separability < kDescriptorsCarry;
    weight = head_weight_for(o.head_weight, carry);
    res.head_on_scan = weight > 0 && !carry;
    if (weight > 0) head.scan_descriptors = described.scan;  // each draw's choice of blocks reads described's
    support_descriptors = &described.support;
  } else if (weight > 0) {
    std::vector<float> all = point_descriptors(target_in, {bo.block_size, 0});
    if (self_support) {  // the support is the scan: one copy
      head.scan_descriptors = std::move(all);
      support_descriptors = &head.scan_descriptors;
    } else {
      black_descriptors = rows_of(all, black);
      head.scan_descriptors = rows_of(all, white);
    }
  }
  res.head_weight = weight;
  head.weight = weight;
  // A support cut from the scored scan, or another scan whose descriptors are like its own, covers
  // its point types (data/block_choice.h, infer/site_head.h support_type_weight).
  const double type_weight = support_type_weight(support_in == nullptr, res.separability);
  SiteEvalRow rows[4];
  const char* const kinds[4][2] = {
      {"prior", "suggest"}, {"prior", "random"}, {"scratch", "suggest"}, {"scratch", "random"}};
  for (int k = 0; k < 4; ++k) rows[k].model = kinds[k][0], rows[k].pick = kinds[k][1];
  for (int d = 0; d < o.draws; ++d) {
    const uint64_t seed = o.seed + static_cast<uint64_t>(d);
    for (BlockPick pick : {BlockPick::kSuggest, BlockPick::kRandom}) {
      const BlockSet blocks = select_support_blocks(support, bo, o.shots, {}, seed, pick, type_weight,
                                                    support_in != nullptr ? &described : nullptr);
      std::vector<uint8_t> unscored;
      if (self_support) {
        unscored = support_point_mask(target, blocks);
        res.unscored_points += std::count(unscored.begin(), unscored.end(), uint8_t{1});
      }
      // A head of the support's points depends on the blocks and the head's classes only: prior
      // and scratch share it.
      std::vector<std::string> head_classes;
      for (int m = 0; m < 2; ++m) {
        const Checkpoint start = m == 0 ? prior : scratch_model(prior, seed);
        const std::vector<Checkpoint> nets = adapt_ensemble(start, blocks, o.recipe, seed, o.ensemble, device);
        Checkpoint adapted = nets[0];
        const EnsembleMembers others = ensemble_members({nets.begin() + 1, nets.end()}, o.norm_stats, device);
        if (o.self_train.rounds > 0)
          adapted = self_train(start, adapted, blocks, target, {}, o.recipe, o.self_train, seg, seed, device).model;
        if (weight > 0 && res.head_on_scan) {
          head.on_scan = true;  // each model's own first sweep labels the scan
        } else if (weight > 0 && (head_classes.empty() || head_classes != adapted.class_names)) {
          head.head =
              train_site_head(support, *support_descriptors, blocks, adapted.class_names, seed, support_in != nullptr);
          head_classes = adapted.class_names;
        }
        const Score s =
            score(adapted, others, target, unscored, seg, o.norm_stats, o.label_shift, res.classes, head, seed, device);
        SiteEvalRow& row = rows[m * 2 + (pick == BlockPick::kRandom ? 1 : 0)];
        row.miou.push_back(s.miou);
        row.oacc.push_back(s.oacc);
        row.class_iou.push_back(s.iou);
        row.support_classes.push_back(classes_in(blocks, res.classes));
        row.shift_moved.push_back(s.shift_moved);
        log::info("site evaluation: draw {} {} {}: mIoU {:.1f}%", d, m == 0 ? "prior" : "scratch",
                  block_pick_name(pick), 100 * s.miou);
      }
    }
  }
  for (auto& r : rows) {
    r.miou_ci = mean_interval_t(r.miou);
    res.rows.push_back(r);
  }
  for (size_t d = 0; d < rows[1].miou.size(); ++d) res.prior_minus_scratch.push_back(rows[1].miou[d] - rows[3].miou[d]);
  res.gain = mean_interval_t(res.prior_minus_scratch);
  return res;
}

std::vector<double> mean_class_iou(const SiteEvalRow& row) {
  const size_t classes = row.class_iou.empty() ? 0 : row.class_iou[0].size();
  std::vector<double> mean(classes, std::nan(""));
  for (size_t c = 0; c < classes; ++c) {
    double sum = 0;
    int n = 0;
    for (const auto& draw : row.class_iou)
      if (c < draw.size() && !std::isnan(draw[c])) sum += draw[c], ++n;
    if (n > 0) mean[c] = sum / n;
  }
  return mean;
}

std::string site_eval_table(const SiteEvalResult& r, const std::string& title) {
  std::string s = fmt::format(
      "### {}\n\n{} support points, {} scored points, {} classes{}{}\n\n", title, r.support_points, r.scored_points,
      r.classes,
      r.head_weight > 0
          ? fmt::format(", descriptor head fused at weight {:g} (trained on {}{})", r.head_weight,
                        r.head_on_scan ? "the scored scan's confident points" : "the support blocks' points",
                        r.separability >= 0 ? fmt::format("; the two scans' descriptors told apart at {:.0f}% "
                                                          "balanced accuracy, they carry under {:.0f}%",
                                                          100 * r.separability, 100 * kDescriptorsCarry)
                                            : std::string())
          : std::string(", the network alone (no descriptor head)"),
      r.unscored_points > 0 ? fmt::format(" (the support is cut from the scored scan: its blocks' points, "
                                          "{} over all draws, are segmented but not scored)",
                                          r.unscored_points)
                            : std::string());
  s += "| model | blocks | draws | mIoU % (mean ± 95% t CI) | per draw |\n|---|---|---|---|---|\n";
  for (const auto& row : r.rows) {
    std::string per;
    for (double v : row.miou) per += fmt::format("{}{:.1f}", per.empty() ? "" : " / ", 100 * v);
    s += fmt::format("| {} | {} | {} | {:.1f} ± {:.1f} | {} |\n", row.model, row.pick, row.miou.size(),
                     100 * row.miou_ci.mean, 100 * row.miou_ci.half_width, per);
  }
  // Per class: where the mIoU is lost, and whether the support blocks held the classes at all.
  s += "\n| model | blocks | classes in the support (of " + fmt::format("{}", r.classes) + ")";
  std::string rule = "|---|---|---";
  for (int c = 0; c < r.classes; ++c) {
    s += fmt::format(" | {} IoU % ({:.1f}% of points)", r.class_names[static_cast<size_t>(c)],
                     100 * r.class_share[static_cast<size_t>(c)]);
    rule += "|---";
  }
  s += " |\n" + rule + "|\n";
  for (const auto& row : r.rows) {
    double held = 0;
    for (int k : row.support_classes) held += static_cast<double>(k) / static_cast<double>(row.support_classes.size());
    s += fmt::format("| {} | {} | {:.1f}", row.model, row.pick, held);
    for (double v : mean_class_iou(row)) s += std::isnan(v) ? std::string(" | —") : fmt::format(" | {:.1f}", 100 * v);
    s += " |\n";
  }
  s += fmt::format("\na constant predictor (the scan's majority class everywhere) scores {:.1f} mIoU\n",
                   100 * r.constant_miou);
  s += fmt::format("\nprior − scratch on the same random blocks: {:+.1f} ± {:.1f} mIoU points (paired, {} draws)\n",
                   100 * r.gain.mean, 100 * r.gain.half_width, r.prior_minus_scratch.size());
  return s;
}

}  // namespace pointmaml
