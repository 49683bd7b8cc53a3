#pragma once
// Files appear complete or not at all: write to a temp name beside the target, fsync, rename.
#include <functional>
#include <ostream>
#include <string>

namespace pointmaml {

/// Writes `path` atomically: `write` fills a stream to "<path>.tmp.<pid>"; on success the data is
/// flushed to disk and renamed over `path`. On any failure (exception, full disk, read-only folder)
/// the temp file is removed, the previous `path` is untouched, and pointmaml::Error says why.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);
void write_file_atomic(const std::string& path, const std::string& bytes);

/// For writers that need a file name (HDF5, libpng): call `write(tmp_path)`, then commit.
void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write);

/// Reads a whole file; Error names the path and the reason when it cannot.
std::string read_file(const std::string& path);

/// Creates `dir` (and parents); Error if it exists as a file or cannot be created/written.
void ensure_directory(const std::string& dir);

}  // namespace pointmaml
