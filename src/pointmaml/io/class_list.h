#pragma once
// Where a class list can come from, for commands that need one without training (`label`):
// a comma-separated list, a class-map file (io/class_map.h), a checkpoint (its header's class
// names, read without the weights), a cloud's sidecar or a cloud/prepared room that has one (or a
// manifest).
#include <string>
#include <vector>

namespace pointmaml {

/// "wall,floor,chair" → {"wall", "floor", "chair"} (spaces around names dropped). Error for an
/// empty name, with its position.
std::vector<std::string> parse_class_list(const std::string& text);

/// The class names a file states: .ckpt (a pointmaml checkpoint's header; Error when it is not
/// one), .json (a sidecar's "class_names" or a manifest's "classes"), a cloud (its sidecar or its
/// dataset's manifest), else a class-map file with a `classes` line. Error naming the file when it
/// states none.
std::vector<std::string> read_class_names(const std::string& path);

}  // namespace pointmaml
