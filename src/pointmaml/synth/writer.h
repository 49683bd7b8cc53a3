#pragma once
// The S3DIS text layout (Stanford3dDataset_v1.2_Aligned_Version): per room a folder with
// Annotations/<class>_<i>.txt, one per object, and <room>.txt with all the room's points;
// every line is `x y z r g b` with 3-decimal metres and integer colours.
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/io/room.h"
#include "pointmaml/synth/scene.h"

namespace pointmaml {

/// Appends the lines `x y z r g b\n` of points [begin, end) of `room` (xyz rounded to mm).
/// room must have rgb; hand-formatted, no locale, no iostreams.
void append_s3dis_lines(std::string& out, const Room& room, int64_t begin, int64_t end);

/// Writes `bytes` to "<path>.tmp.<pid>" and renames it over `path`, so the file is never seen
/// half-written; the previous `path` survives any failure. Unlike write_file_atomic it does not
/// fsync each file (about 10 ms per file: a dataset has thousands): a dataset writer calls
/// sync_filesystem once when all files are in place. Error names the path and the reason.
void write_text_file(const std::string& path, const std::string& bytes);
/// Flushes the filesystem holding `dir` to disk (syncfs); Error when it cannot.
void sync_filesystem(const std::string& dir);

struct WrittenRoom {
  std::vector<std::string> files;  // paths relative to the area folder, in writing order
  int64_t bytes = 0;
};

/// Writes `room` under area_dir/<room_name>/: an annotation file per object that has points
/// (named after its class, numbered 1.. per class in the order the objects come) and the room
/// file with all points in the same order. object: [P] index into `objects`, the points of each
/// object together. Each file is written with write_text_file (complete or absent); call
/// sync_filesystem afterwards to make them durable.
WrittenRoom write_s3dis_room(const std::string& area_dir, const std::string& room_name, const Room& room,
                             const std::vector<int32_t>& object, const std::vector<SynthObject>& objects);

}  // namespace pointmaml
