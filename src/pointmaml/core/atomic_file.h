#pragma once
// Files appear complete or not at all: write to a temp name beside the target, fsync, rename.
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

namespace pointmaml {

/// Writes `path` atomically: `write` fills a stream to "<path>.tmp.<pid>"; on success the data is
/// flushed to disk and renamed over `path`. On any failure (exception, full disk, read-only folder)
/// the temp file is removed, the previous `path` is untouched, and pointmaml::Error says why.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);
void write_file_atomic(const std::string& path, const std::string& bytes);

/// Atomic writes whose wait for the disk runs beside the caller: write() fills "<path>.tmp.<pid>"
/// in the calling thread (any thread) and queues it; one committer thread flushes each queued file
/// to disk, renames it into place and flushes each folder once per batch of queued files. Every
/// file is complete or absent at every moment, as with write_file_atomic, and appears as soon as
/// it is on disk; a caller that writes many files (prepare's rooms) parses the next one while the
/// last is flushed. finish() waits for the queue and throws the first failure (a file that could
/// not be moved into place is removed, its target untouched); the destructor waits too.
class BackgroundCommits {
 public:
  BackgroundCommits();
  ~BackgroundCommits();
  BackgroundCommits(const BackgroundCommits&) = delete;
  BackgroundCommits& operator=(const BackgroundCommits&) = delete;

  void write(const std::string& path, const std::function<void(std::ostream&)>& write);
  void finish();

 private:
  struct Pending {
    std::string tmp, path;
  };
  void run();

  std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Pending> queue_;
  bool busy_ = false, stop_ = false;
  std::string error_;  // the first failure, reported by finish()
  std::thread committer_;
};

/// For writers that need a file name (HDF5, libpng): call `write(tmp_path)`, then commit.
void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write);

/// Reads a whole file; Error names the path and the reason when it cannot.
std::string read_file(const std::string& path);

/// Creates `dir` (and parents); Error if it exists as a file or cannot be created/written.
void ensure_directory(const std::string& dir);

}  // namespace pointmaml
