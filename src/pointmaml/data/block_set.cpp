#include "pointmaml/data/block_set.h"

#include <unordered_map>

#include "pointmaml/core/check.h"

namespace pointmaml {

void append_blocks(BlockSet& all, const BlockSet& more) {
  if (more.size() == 0) return;
  if (all.size() == 0 && all.room_names.empty()) all.points = more.points;
  PM_CHECK(all.points == more.points, "append_blocks: expected blocks of ", all.points,
           " points, got ", more.points);
  std::unordered_map<std::string, int32_t> index;
  for (size_t i = 0; i < all.room_names.size(); ++i) index[all.room_names[i]] = static_cast<int32_t>(i);
  std::vector<int32_t> remap(more.room_names.size());
  for (size_t i = 0; i < more.room_names.size(); ++i) {
    auto it = index.find(more.room_names[i]);
    if (it == index.end()) {
      it = index.emplace(more.room_names[i], static_cast<int32_t>(all.room_names.size())).first;
      all.room_names.push_back(more.room_names[i]);
    }
    remap[i] = it->second;
  }
  const bool had_index = all.point_index.size() == all.label.size();
  all.data.insert(all.data.end(), more.data.begin(), more.data.end());
  all.label.insert(all.label.end(), more.label.begin(), more.label.end());
  for (int32_t r : more.room) all.room.push_back(r < 0 ? -1 : remap[static_cast<size_t>(r)]);
  if (had_index && more.point_index.size() == more.label.size()) {
    all.point_index.insert(all.point_index.end(), more.point_index.begin(), more.point_index.end());
  } else {
    all.point_index.clear();
  }
  if (more.with_replacement.size() == static_cast<size_t>(more.size())) {
    all.with_replacement.insert(all.with_replacement.end(), more.with_replacement.begin(),
                                more.with_replacement.end());
  } else {
    all.with_replacement.resize(static_cast<size_t>(all.size()), 0);
  }
}

}  // namespace pointmaml
