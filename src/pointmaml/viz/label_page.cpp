#include "pointmaml/viz/label_page.h"

#include <fmt/format.h>

#include <algorithm>

#include "pointmaml/core/check.h"
#include "pointmaml/data/block_features.h"
#include "pointmaml/viz/html.h"
#include "pointmaml/viz/viewer.h"

namespace pointmaml {

Json label_payload(const LabelTask& t, const LabelPageOptions& o) {
  const int64_t n = t.scan.size();
  // Every point of the chosen blocks, and a subsample of the others for context.
  std::vector<int64_t> others;
  for (int64_t i = 0; i < n; ++i)
    if (t.member[static_cast<size_t>(i)] < 0) others.push_back(i);
  const std::vector<int64_t> pick = display_subset(static_cast<int64_t>(others.size()), o.max_context_points, o.seed);
  std::vector<uint8_t> keep(static_cast<size_t>(n), 0);
  for (int64_t i = 0; i < n; ++i)
    if (t.member[static_cast<size_t>(i)] >= 0) keep[static_cast<size_t>(i)] = 1;
  for (const int64_t j : pick) keep[static_cast<size_t>(others[static_cast<size_t>(j)])] = 1;
  Room shown;
  shown.name = t.scan.name;
  shown.origin = t.scan.origin;
  std::vector<int64_t> rows;
  std::vector<uint8_t> block;
  for (int64_t i = 0; i < n; ++i) {
    if (!keep[static_cast<size_t>(i)]) continue;
    rows.push_back(i);
    shown.xyz.insert(shown.xyz.end(), &t.scan.xyz[static_cast<size_t>(3 * i)],
                     &t.scan.xyz[static_cast<size_t>(3 * i)] + 3);
    if (t.scan.has_rgb())
      shown.rgb.insert(shown.rgb.end(), &t.scan.rgb[static_cast<size_t>(3 * i)],
                       &t.scan.rgb[static_cast<size_t>(3 * i)] + 3);
    const int32_t m = t.member[static_cast<size_t>(i)];
    block.push_back(m < 0 ? 255 : static_cast<uint8_t>(m));
  }
  PM_CHECK(t.chosen.size() < 255, "label: expected fewer than 255 blocks to label, got ", t.chosen.size());
  ViewerOptions vo;
  vo.max_points = std::max<int64_t>(1, static_cast<int64_t>(rows.size()));
  ViewerCloud v = make_viewer_cloud(shown, nullptr, nullptr, t.classes, vo);
  v.total_points = n;
  for (size_t j = 0; j < rows.size(); ++j) v.index[j] = static_cast<uint32_t>(rows[j]);
  Json p = viewer_payload(v);
  p["kind"] = "label";
  p["block"] = base64_encode(block.data(), block.size());
  // The grid in the page's coordinates (the scan's minus the centre).
  const RoomFrame frame = room_frame(t.scan);
  const int64_t nx = block_count(frame.extent[0], t.block_size, t.block_size),
                ny = block_count(frame.extent[1], t.block_size, t.block_size);
  Json chosen = Json::array();
  std::vector<int64_t> count(t.chosen.size(), 0);
  for (const int32_t m : t.member)
    if (m >= 0) ++count[static_cast<size_t>(m)];
  for (size_t k = 0; k < t.chosen.size(); ++k)
    chosen.push_back({{"id", t.chosen[k]}, {"bx", t.cells[k][0]}, {"by", t.cells[k][1]}, {"points", count[k]}});
  p["blocks"] = {{"size", t.block_size},
                 {"origin", {frame.lo[0] - v.center[0], frame.lo[1] - v.center[1]}},
                 {"nx", nx},
                 {"ny", ny},
                 {"zmin", frame.lo[2] - v.center[2]},
                 {"zmax", frame.lo[2] + frame.extent[2] - v.center[2]},
                 {"chosen", chosen}};
  p["mode"] = o.serve ? "serve" : "file";
  p["storage_key"] = t.fingerprint;
  p["out"] = o.out;
  p["labels_name"] = o.labels_name;
  p["apply_command"] = o.apply_command;
  Json header = labels_file_json(t, {});
  for (const char* k : {"rows", "labels", "count", "format", "version"}) header.erase(k);
  p["labels_header"] = header;
  return p;
}

std::string label_page(const LabelTask& t, const LabelPageOptions& o) {
  HtmlReport page("label the support blocks of " + t.scan.name);
  int64_t block_points = 0;
  for (const int32_t m : t.member) block_points += m >= 0;
  page.add_paragraph(
      fmt::format("Paint a class on the points of the {} outlined blocks ({} points, {} m blocks, chosen from "
                  "geometry and colour by "
                  "suggest-blocks among the scan's {}). Pick a class, then brush (left-drag) or box-select; "
                  "the eraser unpaints, undo takes "
                  "the last stroke back. Points you leave unpainted are not in the support. {}",
                  t.chosen.size(), block_points, t.block_size, t.candidates,
                  o.serve ? "Every change is saved to " + o.out + " at once; press done when finished."
                          : "Your labels are kept in this browser as you go; press save labels to download "
                            "them, then run the command shown."));
  page.add_widget(label_payload(t, o));
  return page.str();
}

}  // namespace pointmaml
