#pragma once
// Class names → label indices: S3DIS's 13 classes by default, or a dataset's own list from a file.
//
// Class-map file format (text, one directive per line; `#` starts a comment; blank lines ok;
// names are case-insensitive):
//   classes ground tree building   # optional, first directive: this dataset's class list, in
//                                  # index order (replaces S3DIS's 13)
//   unknown clutter                # optional: where names not in the map go: a class name, an
//                                  # index, or `error` (default: clutter for S3DIS's list, error
//                                  # for a custom list)
//   stairs clutter                 # `name othername`: name is an alias of class othername
//   stairs 12                      # `name index`: name is an alias of class `index`
// Without a `classes` line the class list is S3DIS's 13 and the other lines add aliases.
// Any other line (three words, an index out of range, an unknown target) is an Error naming
// path:line.
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pointmaml {

/// S3DIS's 13 classes in canonical order: ceiling floor wall beam column window door table chair
/// sofa bookcase board clutter.
const std::vector<std::string>& s3dis_class_names();

class ClassMap {
 public:
  /// S3DIS's 13 classes; unknown names (e.g. `stairs`) map to clutter with a warning once per name.
  ClassMap();
  /// Reads a class-map file (format above); Error with path:line for a bad line.
  static ClassMap load(const std::string& path);
  /// The class map of a file, or S3DIS's default when path is empty.
  static ClassMap load_or_default(const std::string& path);

  /// Index of a class or alias name. Unknown names go to the `unknown` class (a warning once per
  /// name for the whole program run, unless the file's own `unknown <class>` line asked for it), or
  /// Error when the map has none. Thread-safe.
  int index_of(const std::string& name) const;
  /// Like index_of, but tells whether the name was unknown (mapped through the fallback).
  int index_of(const std::string& name, bool* was_unknown) const;
  /// Class names in index order.
  const std::vector<std::string>& names() const { return names_; }
  int num_classes() const { return static_cast<int>(names_.size()); }
  /// Index unknown names map to, or -1 when they are an error.
  int unknown_index() const { return unknown_; }

 private:
  struct Warned;  // names already warned about, shared by copies of the map

  std::vector<std::string> names_;
  std::map<std::string, int> index_;  // lower-case name or alias → index
  int unknown_ = -1;
  bool unknown_declared_ = false;  // the file's own `unknown <class>` line: its names are mapped without a warning
  std::string source_ = "the S3DIS class map";
  std::shared_ptr<Warned> warned_;
};

struct Room;
/// The names of a room's label values: its own (sidecar, manifest, file header), else S3DIS's 13
/// when every label is below 13, else "class 0" … "class L" up to its largest label (mOSD's object
/// ids 1, 20 and 30 are no S3DIS classes: a picture must not call them "floor" and "unknown"), at
/// most kMaxGenericClasses of them (labels beyond are codes: a class map names them).
constexpr int32_t kMaxGenericClasses = 256;
std::vector<std::string> label_names_of(const Room& room);

/// A cloud's label values, as written in its file (Oakland's codes 1004, 1200, …), mapped by
/// name through `map` to its dense classes; the room then carries the map's class names.
void apply_class_map(Room& room, const ClassMap& map);

}  // namespace pointmaml
