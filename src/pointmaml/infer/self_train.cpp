#include "pointmaml/infer/self_train.h"

#include <algorithm>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/blocks.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/infer/site_adapt.h"

namespace pointmaml {
namespace {

// The scan's confident points, labelled with the prediction (as class ids of `names`).
Room confident_points(const Room& scan, const Segmentation& s, const std::vector<int32_t>& to_class,
                      const std::vector<uint8_t>& skip, const SelfTrainOptions& o) {
  const std::vector<uint8_t> keep =
      confident_mask(s, static_cast<int>(to_class.size()), skip, o.confidence, o.top_fraction);
  Room r;
  r.name = scan.name + ".pseudo";
  r.origin = scan.origin;
  r.class_names = scan.class_names;
  for (int64_t i = 0; i < scan.size(); ++i) {
    const size_t u = static_cast<size_t>(i);
    if (!keep[u]) continue;
    r.xyz.insert(r.xyz.end(), scan.xyz.begin() + 3 * i, scan.xyz.begin() + 3 * i + 3);
    if (scan.has_rgb()) r.rgb.insert(r.rgb.end(), scan.rgb.begin() + 3 * i, scan.rgb.begin() + 3 * i + 3);
    r.label.push_back(to_class[static_cast<size_t>(s.label[u])]);
  }
  return r;
}

}  // namespace

std::vector<uint8_t> confident_mask(const Segmentation& s, int classes, const std::vector<uint8_t>& skip,
                                    double confidence, double top_fraction) {
  // Per predicted class: the confidence of its top fraction.
  std::vector<std::vector<float>> by_class(static_cast<size_t>(classes));
  for (const int32_t l : s.label)
    PM_CHECK(l >= 0 && l < classes, "pseudo-labels: expected labels in 0..", classes - 1, ", got ", l);
  for (size_t i = 0; i < s.label.size(); ++i) {
    if (skip.empty() || !skip[i]) by_class[static_cast<size_t>(s.label[i])].push_back(s.confidence[i]);
  }
  std::vector<float> cut(static_cast<size_t>(classes), 2.0f);
  for (size_t c = 0; c < by_class.size(); ++c) {
    auto& v = by_class[c];
    if (v.empty()) continue;
    const size_t k = std::min(v.size() - 1, static_cast<size_t>((1.0 - top_fraction) * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    cut[c] = std::min(static_cast<float>(confidence), v[k]);
  }
  std::vector<uint8_t> keep(s.label.size(), 0);
  for (size_t i = 0; i < keep.size(); ++i)
    keep[i] = (skip.empty() || !skip[i]) && s.confidence[i] >= cut[static_cast<size_t>(s.label[i])];
  return keep;
}

SelfTrainResult self_train(const Checkpoint& start, const Checkpoint& adapted, const BlockSet& support,
                           const Room& scan, const std::vector<uint8_t>& skip, const AdaptOptions& recipe,
                           const SelfTrainOptions& o, const SegmentOptions& segment, uint64_t seed,
                           const at::Device& device) {
  PM_CHECK(o.rounds >= 0 && o.confidence >= 0 && o.confidence <= 1 && o.top_fraction >= 0 && o.top_fraction <= 1 &&
               o.max_blocks >= 1,
           "self-training: expected rounds >= 0, confidence and top fraction in [0, 1], max blocks >= 1; got ",
           o.rounds, ", ", o.confidence, ", ", o.top_fraction, ", ", o.max_blocks);
  PM_CHECK(skip.empty() || static_cast<int64_t>(skip.size()) == scan.size(),
           "self-training: expected one skip flag per point");
  SelfTrainResult res;
  res.model = adapted;
  // The support's label values name classes of this list; the pseudo labels use the same values.
  const std::vector<std::string>& names = support.class_names.empty() ? s3dis_class_names() : support.class_names;
  Room unlabelled = scan;
  unlabelled.label.clear();
  unlabelled.class_names = names;
  BlockOptions bo;
  bo.points = support.points;
  bo.block_size = support.block_size > 0 ? support.block_size : json_value(start.features, "block_size", 1.0);
  bo.stride = bo.block_size;
  bo.features = support.features;
  bo.min_points = std::max(10, bo.points / 8);
  for (int round = 0; round < o.rounds; ++round) {
    SegmentOptions so = segment;
    so.features = support.features;
    so.progress = false;
    so.ensemble.clear();  // the model being self-trained alone labels the scan
    const Segmentation s = segment_room(unlabelled, res.model.params().to(device), res.model.arch, nullptr, so, device);
    const Room pseudo = confident_points(unlabelled, s, head_to_class_ids(res.model.class_names, names), skip, o);
    res.pseudo_points = pseudo.size();
    if (pseudo.size() == 0) break;
    bo.seed = seed + static_cast<uint64_t>(round);
    BlockSet blocks = make_blocks(pseudo, bo);
    if (blocks.size() == 0) break;
    Rng rng = Rng::derive(seed, 0x5354 + static_cast<uint64_t>(round));
    std::vector<int64_t> pick = rng.choose(blocks.size(), std::min<int64_t>(o.max_blocks, blocks.size()));
    std::sort(pick.begin(), pick.end());
    blocks = subset_blocks(blocks, pick);
    res.pseudo_blocks = blocks.size();
    BlockSet train = support;
    append_blocks(train, blocks);
    log::info(
        "self-training round {}: {} confident points of {}, {} pseudo-labelled blocks beside the {} support blocks",
        round + 1, pseudo.size(), scan.size(), blocks.size(), support.size());
    res.model = adapt_to_site(start, train, recipe, seed, device);
  }
  return res;
}

}  // namespace pointmaml
