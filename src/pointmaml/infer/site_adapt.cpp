#include "pointmaml/infer/site_adapt.h"

#include <algorithm>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/rng.h"
#include "pointmaml/data/protocols.h"

namespace pointmaml {

BlockSet select_support_blocks(const Room& room, const BlockOptions& bo, int k_shot, const std::vector<int64_t>& ids,
                               uint64_t seed) {
  PM_CHECK(room.has_label(), room.name, ": expected a labelled scan for the support, got one without labels");
  BlockOptions o = bo;
  o.stride = o.block_size;  // disjoint blocks: the support never overlaps itself
  const BlockSet all = make_blocks(room, o);
  std::vector<int64_t> chosen = ids;
  if (chosen.empty()) {
    PM_CHECK(k_shot >= 1 && k_shot <= all.size(), room.name, ": expected 1 <= --shots <= ", all.size(),
             " (the blocks of at least ", o.min_points, " points), got ", k_shot);
    Rng rng = Rng::derive(seed, 0x5170);
    chosen = rng.choose(all.size(), k_shot);
    std::sort(chosen.begin(), chosen.end());
  }
  for (int64_t b : chosen) {
    PM_CHECK(b >= 0 && b < all.size(), room.name, ": expected block ids in 0..", all.size() - 1, ", got ", b);
  }
  return subset_blocks(all, chosen);
}

std::vector<int32_t> head_to_class_ids(const std::vector<std::string>& names) {
  const auto& s3 = s3dis_class_names();
  std::vector<int32_t> ids;
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find(s3.begin(), s3.end(), names[i]);
    ids.push_back(it == s3.end() ? static_cast<int32_t>(i) : static_cast<int32_t>(it - s3.begin()));
  }
  return ids;
}

Checkpoint adapt_to_site(const Checkpoint& model, const BlockSet& support, const AdaptOptions& opts, uint64_t seed,
                         const at::Device& device) {
  PM_CHECK(support.size() > 0, "adapt: expected at least one support block, got none");
  const auto& s3 = s3dis_class_names();
  std::vector<int> present;
  for (uint8_t l : support.label) {
    if (l < s3.size() && std::find(present.begin(), present.end(), l) == present.end()) present.push_back(l);
  }
  std::sort(present.begin(), present.end());
  PM_CHECK(!present.empty(), "adapt: expected labelled support points, got none");
  Checkpoint out = model;
  out.groups.clear();
  PointNetOptions arch = model.arch;
  Params theta = model.params().to(device);
  std::vector<int> classes;
  const bool full_head = model.class_names == s3;
  if (full_head) {
    for (int c = 0; c < static_cast<int>(s3.size()); ++c) classes.push_back(c);
  } else {
    classes = present;
    theta = replace_head(theta, arch, static_cast<int>(classes.size()), seed);
    out.class_names.clear();
    for (int c : classes) out.class_names.push_back(s3[static_cast<size_t>(c)]);
    log::info("adapt: the model's head ({} outputs) is replaced by one for the {} classes of the support", model.arch.classes,
              classes.size());
  }
  // Support labels → head labels.
  std::vector<int> map(256, 0);
  for (size_t i = 0; i < classes.size(); ++i) map[static_cast<size_t>(classes[i])] = static_cast<int>(i);
  Batch b;
  b.x = at::from_blob(const_cast<float*>(support.data.data()), {support.size(), support.points, kFeatureDim}, at::kFloat).clone().to(device);
  std::vector<int64_t> y(support.label.size());
  for (size_t i = 0; i < y.size(); ++i) y[i] = map[support.label[i]];
  b.y = at::from_blob(y.data(), {support.size(), support.points}, at::kLong).clone().to(device);
  Params rates;
  AdaptOptions a = opts;
  if (model.groups.count("lslr") != 0 && full_head) {
    rates = model.groups.at("lslr").to(device);
    a.rates = &rates;
  }
  out.arch = arch;
  out.groups["params"] = adapt(theta, arch, b, a).to(at::kCPU);
  out.state = {{"kind", "adapted"}, {"from", json_value(model.state, "kind", "?")}, {"support_blocks", support.size()},
               {"steps", opts.steps}, {"lr", opts.lr}};
  return out;
}

}  // namespace pointmaml
