#include "pointmaml/infer/site_head.h"

#include <fmt/format.h>

#include <algorithm>

#include "pointmaml/core/check.h"
#include "pointmaml/data/point_descriptors.h"
#include "pointmaml/data/voxel_centroids.h"
#include "pointmaml/infer/segmenter.h"
#include "pointmaml/infer/self_train.h"
#include "pointmaml/infer/site_adapt.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"

namespace pointmaml {

double head_weight_for(double requested, bool another_scan) {
  return requested >= 0 ? requested : another_scan ? kHeadWeightAnotherScan : kHeadWeight;
}

double parse_head_weight(const std::string& text) {
  if (text == "auto") return kHeadWeightAuto;
  double w = -1;
  size_t used = 0;
  try {
    w = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  PM_CHECK(used == text.size() && used > 0 && w >= 0 && w <= 1,
           "--head-weight: expected auto or a number in 0..1, got '", text, "'");
  return w;
}

DescriptorModel head_model(bool another_scan) {
  return another_scan ? DescriptorModel::kExtraTrees : DescriptorModel::kLogistic;
}

DescriptorClassifierOptions head_classifier_options(uint64_t seed, bool another_scan) {
  DescriptorClassifierOptions o;
  o.model = head_model(another_scan);
  o.seed = seed;
  return o;
}

DescriptorClassifier train_site_head(const Room& room, const std::vector<float>& descriptors, const BlockSet& support,
                                     const std::vector<std::string>& head_classes, uint64_t seed, bool another_scan) {
  PM_CHECK(room.has_label(), room.name, ": the descriptor head needs the support's labels");
  PM_CHECK(descriptors.size() == static_cast<size_t>(room.size()) * kDescriptorDim, room.name,
           ": expected the room's point descriptors, got ", descriptors.size(), " values");
  const std::vector<std::string>& names = room.class_names.empty() ? s3dis_class_names() : room.class_names;
  std::vector<int32_t> to_head(names.size(), -1);
  for (size_t c = 0; c < names.size(); ++c) {
    const auto it = std::find(head_classes.begin(), head_classes.end(), names[c]);
    if (it != head_classes.end()) to_head[c] = static_cast<int32_t>(it - head_classes.begin());
  }
  const std::vector<uint8_t> in = support_point_mask(room, support);
  std::vector<float> x;
  std::vector<int32_t> y;
  for (int64_t i = 0; i < room.size(); ++i) {
    if (!in[static_cast<size_t>(i)]) continue;
    const int32_t l = room.label[static_cast<size_t>(i)];
    if (l < 0 || static_cast<size_t>(l) >= to_head.size() || to_head[static_cast<size_t>(l)] < 0) continue;
    x.insert(x.end(), descriptors.begin() + i * kDescriptorDim, descriptors.begin() + (i + 1) * kDescriptorDim);
    y.push_back(to_head[static_cast<size_t>(l)]);
  }
  return train_descriptor_classifier(x, y, kDescriptorDim, static_cast<int>(head_classes.size()),
                                     head_classifier_options(seed, another_scan));
}

std::vector<int64_t> same_points(const Room& support, const Room& scan) {
  Centroids c;  // the scan's points as a k-d tree's
  c.xyz.assign(scan.xyz.begin(), scan.xyz.end());
  CentroidTree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  std::vector<int64_t> row(static_cast<size_t>(support.size()), -1);
  for (int64_t i = 0; i < support.size(); ++i) {
    const double q[3] = {support.xyz[static_cast<size_t>(3 * i)], support.xyz[static_cast<size_t>(3 * i + 1)],
                         support.xyz[static_cast<size_t>(3 * i + 2)]};
    uint32_t nearest = 0;
    double d2 = 0;
    if (tree.knnSearch(q, 1, &nearest, &d2) == 1 && d2 <= 1e-6) row[static_cast<size_t>(i)] = nearest;
  }
  return row;
}

bool support_is_the_scans(const std::vector<int64_t>& at) {
  const auto matched = std::count_if(at.begin(), at.end(), [](int64_t r) { return r >= 0; });
  return !at.empty() && matched >= static_cast<std::ptrdiff_t>(at.size()) * 9 / 10;
}

Room scan_with_support_labels(const Room& scan, const Room& support, const std::vector<int64_t>& at) {
  PM_CHECK(support.has_label() && at.size() == static_cast<size_t>(support.size()), support.name,
           ": expected a labelled support and its points' rows in the scan");
  Room r = scan;
  r.class_names = support.class_names;
  const int32_t outside =
      static_cast<int32_t>(r.class_names.empty() ? s3dis_class_names().size() : r.class_names.size());
  r.label.assign(static_cast<size_t>(scan.size()), outside);
  for (size_t i = 0; i < at.size(); ++i)
    if (at[i] >= 0) r.label[static_cast<size_t>(at[i])] = support.label[i];
  return r;
}

bool support_is_a_part(const std::vector<int64_t>& at, const Room& scan) {
  return support_is_the_scans(at) && static_cast<double>(at.size()) < 0.9 * static_cast<double>(scan.size());
}

Room read_support_file(const std::string& path, const SupportRead& how) {
  Room room = read_cloud(path, how.cloud);
  if (!how.class_map.empty()) apply_class_map(room, ClassMap::load(how.class_map));
  return room;
}

SupportScan support_scan(const std::string& path, const Room& scan, const Levelling& scan_levelling, UpAxis up,
                         const SupportRead& how) {
  SupportScan s;
  if (path.empty() || (path.size() > 3 && path.substr(path.size() - 3) == ".h5")) return s;
  s.room = read_support_file(path, how);  // as load_support reads it: the support blocks index its rows
  s.at = level_as_scan(s.room, scan, scan_levelling, up, path);
  return s;
}

std::vector<int64_t> level_as_scan(Room& support, const Room& scan, const Levelling& scan_levelling, UpAxis up,
                                   const std::string& what) {
  Room turned;
  if (scan_levelling.rotated) {
    turned = support;
    apply_levelling(turned, scan_levelling);
  }
  std::vector<int64_t> at = same_points(scan_levelling.rotated ? turned : support, scan);
  if (support_is_the_scans(at)) {
    if (scan_levelling.rotated) support = std::move(turned);
    return at;
  }
  level_scan(support, up, what);  // another scan: levelled by its own plane
  return same_points(support, scan);
}

std::vector<uint8_t> user_labelled(const Room& scan, const BlockSet& support, const SupportScan& s, bool same_file) {
  if (same_file) return support_point_mask(scan, support);
  if (!support_is_the_scans(s.at)) return {};
  std::vector<uint8_t> mask(static_cast<size_t>(scan.size()), 0);
  if (support_is_a_part(s.at, scan)) {  // painted points
    for (int64_t r : s.at)
      if (r >= 0) mask[static_cast<size_t>(r)] = 1;
    return mask;
  }
  // A labelled copy of the scan: its support blocks' points, at their rows in the scan.
  const std::vector<uint8_t> in = support_point_mask(s.room, support);
  for (size_t i = 0; i < in.size(); ++i)
    if (in[i] && s.at[i] >= 0) mask[static_cast<size_t>(s.at[i])] = 1;
  return mask;
}

double support_type_weight(bool own, double separability) {
  return own || (separability >= 0 && separability < kTypesCarry) ? kTypeCoverageWeight : 0.0;
}

bool describe_site(const Room& scan, const Room& support, double block_size, int threads, SiteDescriptors& d,
                   std::string* why) {
  if (d.block_size == block_size && !d.scan.empty() && (support.size() == 0 || !d.support.empty())) return true;
  const int64_t described = scan.size() + support.size();
  const double need = kDescriptorBytesPerPoint * static_cast<double>(described);
  const double have = available_memory_bytes();
  if (have > 0 && need > have / 2) {
    if (why)
      *why = fmt::format("its descriptors of {} points would need {:.2f} GB, more than half of the {:.2f} GB available",
                         described, need / 1e9, have / 1e9);
    return false;
  }
  const DescriptorOptions o{block_size, threads};
  d.block_size = block_size;
  d.scan = point_descriptors(scan, o);
  d.support.clear();
  d.separability = -1;
  if (support.size() > 0) {
    d.support = point_descriptors(support, o);
    d.separability = descriptor_separability(d.support, d.scan, kDescriptorDim);
  }
  return true;
}

SegmentHead segment_head(const Room& scan, const Room& support, const std::vector<int64_t>& at, const BlockSet& blocks,
                         const std::vector<std::string>& head_classes, double requested, double block_size, int threads,
                         uint64_t seed, SiteDescriptors* described) {
  SegmentHead out;
  if (requested == 0) return out;
  PM_CHECK(at.size() == static_cast<size_t>(support.size()), "descriptor head: expected the support's same_points");
  const int64_t matched = std::count_if(at.begin(), at.end(), [](int64_t r) { return r >= 0; });
  const bool from_scan = support_is_the_scans(at);
  out.weight = head_weight_for(requested);
  // The descriptors of the scan (and of another scan's support) before the segmentation's own memory.
  SiteDescriptors local;
  SiteDescriptors& d = described != nullptr ? *described : local;
  std::string why;
  static const Room kNone;
  if (!describe_site(scan, from_scan ? kNone : support, block_size, threads, d, &why)) {
    out.weight = 0;
    out.line = fmt::format("descriptor head: off ({}); --head-weight 0 to say so, or segment the scan in parts", why);
    return out;
  }
  out.scan_descriptors = std::move(d.scan);
  out.separability = from_scan ? -1 : d.separability;
  if (!from_scan && support.size() > 0 && d.separability < kDescriptorsCarry) {  // another scan whose descriptors carry
    out.weight = head_weight_for(requested, true);
    out.head = train_site_head(support, d.support, blocks, head_classes, seed, true);
    out.line = fmt::format(
        "descriptor head: Extra-Trees on {} point descriptors at {:g} m, trained on the support blocks' "
        "points (another scan, whose descriptors are like this scan's: a logistic regression tells the two apart "
        "at {:.0f}% balanced accuracy, under {:.0f}%), fused at weight {:g}",
        kDescriptorDim, block_size, 100 * d.separability, 100 * kDescriptorsCarry, out.weight);
    return out;
  }
  if (!from_scan) {  // trained on this scan's confident points (segment_with_head)
    out.on_scan = true;
    const std::string why =
        support.size() == 0
            ? std::string("the support is a block file")
            : fmt::format(
                  "the support is another scan, {} of its {} points are this scan's, and a logistic "
                  "regression tells their descriptors apart at {:.0f}% balanced accuracy: they do not carry",
                  matched, support.size(), 100 * out.separability);
    out.line = fmt::format(
        "descriptor head: a softmax regression on {} point descriptors at {:g} m, trained on this scan's points that "
        "the adapted network labels confidently ({}), fused at weight {:g}",
        kDescriptorDim, block_size, why, out.weight);
    return out;
  }
  if (support_is_a_part(at, scan)) {  // painted: the blocks were cut from the scan (load_support)
    out.head =
        train_site_head(scan_with_support_labels(scan, support, at), out.scan_descriptors, blocks, head_classes, seed);
  } else {  // the scan labelled: its own descriptors at the support's points
    std::vector<float> support_descriptors(static_cast<size_t>(support.size()) * kDescriptorDim, 0.0f);
    for (int64_t i = 0; i < support.size(); ++i)
      if (at[static_cast<size_t>(i)] >= 0)
        std::copy_n(out.scan_descriptors.begin() + at[static_cast<size_t>(i)] * kDescriptorDim, kDescriptorDim,
                    support_descriptors.begin() + i * kDescriptorDim);
    out.head = train_site_head(support, support_descriptors, blocks, head_classes, seed);
  }
  out.line = fmt::format(
      "descriptor head: a softmax regression on {} point descriptors at {:g} m, trained on the support blocks' points "
      "(the scan's own), fused at weight {:g}",
      kDescriptorDim, block_size, out.weight);
  return out;
}

bool descriptors_carry(const std::vector<float>& support_descriptors, const std::vector<float>& scan_descriptors,
                       double* separability) {
  const double s = descriptor_separability(support_descriptors, scan_descriptors, kDescriptorDim);
  if (separability) *separability = s;
  return s < kDescriptorsCarry;
}

DescriptorClassifier train_scan_head(const std::vector<float>& descriptors, const Segmentation& first, int classes,
                                     uint64_t seed) {
  PM_CHECK(descriptors.size() == first.label.size() * kDescriptorDim,
           "descriptor head: expected the scan's descriptors and its first segmentation, got ", descriptors.size(),
           " values for ", first.label.size(), " points");
  const SelfTrainOptions rule;  // DODA's: confidence above 0.7, or the top 30% of the class
  const std::vector<uint8_t> keep = confident_mask(first, classes, {}, rule.confidence, rule.top_fraction);
  std::vector<int32_t> y(first.label.size(), -1);
  for (size_t i = 0; i < y.size(); ++i)
    if (keep[i]) y[i] = first.label[i];
  return train_descriptor_classifier(descriptors, y, kDescriptorDim, classes, head_classifier_options(seed, false));
}

Segmentation segment_with_head(SegmentHead& head, int classes, const HeadSweep& sweep, uint64_t seed) {
  if (head.weight <= 0) return sweep({}, false);
  const bool again = head.on_scan;
  if (head.on_scan) {
    head.head = train_scan_head(head.scan_descriptors, sweep({}, false), classes, seed);
    head.on_scan = false;
  }
  return sweep(fuse_with_head(head.head, head.scan_descriptors, static_cast<float>(head.weight)), again);
}

std::function<void(int64_t, float*)> fuse_with_head(const DescriptorClassifier& head,
                                                    const std::vector<float>& descriptors, float w) {
  PM_CHECK(w >= 0 && w <= 1, "descriptor head: expected a fusion weight in 0..1, got ", w);
  PM_CHECK(head.classes <= 256, "descriptor head: at most 256 classes, got ", head.classes);
  return [&head, &descriptors, w](int64_t row, float* p) {
    float ph[256];
    head.probabilities(descriptors.data() + row * kDescriptorDim, ph);
    fuse_probabilities(p, ph, head.classes, w, &head.trained);
  };
}

}  // namespace pointmaml
