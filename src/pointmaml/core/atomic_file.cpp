#include "pointmaml/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"

namespace fs = std::filesystem;

namespace pointmaml {
namespace {

std::string temp_name(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string parent_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

// The flushed temp file moved over path (removed when that fails).
void move_into_place(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::error_code ec;
    fs::remove(tmp, ec);
    fail(cat(path, ": could not move the finished file into place: ", reason));
  }
}

void commit(const std::string& tmp, const std::string& path) {
  fsync_path(tmp);
  move_into_place(tmp, path);
  fsync_path(parent_of(path));
}

void check_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  if (!fs::exists(parent, ec)) fs::create_directories(parent, ec);
  PM_CHECK(fs::is_directory(parent, ec), path, ": expected the folder ", parent.string(), " to be a directory, got ",
           fs::exists(parent, ec) ? "a file" : "an error creating it");
}

// Fills the temp file of path with `write`; removed again on any failure.
std::string write_temp(const std::string& path, const std::function<void(std::ostream&)>& write) {
  check_parent(path);
  const std::string tmp = temp_name(path);
  try {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    PM_CHECK(out.good(), path, ": could not open for writing (", std::strerror(errno),
             "); check that the folder exists and is writable");
    write(out);
    out.flush();
    PM_CHECK(out.good(), path, ": write failed (", std::strerror(errno), "), disk full?");
    out.close();
    PM_CHECK(!out.fail(), path, ": closing failed (", std::strerror(errno), "), disk full?");
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  return tmp;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write) {
  commit(write_temp(path, write), path);
}

void write_file_atomic(const std::string& path, const std::string& bytes) {
  write_file_atomic(path,
                    [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

void write_path_atomic(const std::string& path, const std::function<void(const std::string&)>& write) {
  check_parent(path);
  const std::string tmp = temp_name(path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  PM_CHECK(fs::exists(tmp, ec), path, ": the writer produced no file");
  commit(tmp, path);
}

BackgroundCommits::BackgroundCommits() : committer_([this] { run(); }) {}

BackgroundCommits::~BackgroundCommits() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  committer_.join();  // the queued files are committed first
  if (!error_.empty()) log::warn("{}", error_);
}

void BackgroundCommits::write(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::string tmp = write_temp(path, write);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back({std::move(tmp), path});
  }
  wake_.notify_one();
}

void BackgroundCommits::finish() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [&] { return queue_.empty() && !busy_; });
  if (!error_.empty()) {
    std::string e;
    e.swap(error_);
    fail(e);
  }
}

void BackgroundCommits::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopped, nothing left
    std::deque<Pending> batch;
    batch.swap(queue_);
    busy_ = true;
    lock.unlock();
    // Every file of the batch on disk, then each moved into place, then each folder flushed once.
    for (const auto& p : batch) fsync_path(p.tmp);
    std::vector<std::string> folders, failures;
    for (const auto& p : batch) {
      try {
        move_into_place(p.tmp, p.path);
        const std::string f = parent_of(p.path);
        if (std::find(folders.begin(), folders.end(), f) == folders.end()) folders.push_back(f);
      } catch (const std::exception& e) {
        failures.push_back(e.what());
      }
    }
    for (const auto& f : folders) fsync_path(f);
    lock.lock();
    if (error_.empty() && !failures.empty()) error_ = failures.front();
    busy_ = false;
    idle_.notify_all();
  }
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  PM_CHECK(fs::exists(path, ec), path, ": no such file");
  PM_CHECK(!fs::is_directory(path, ec), path, ": expected a file, got a directory");
  std::ifstream in(path, std::ios::binary);
  PM_CHECK(in.good(), path, ": could not open (", std::strerror(errno), ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  PM_CHECK(!in.bad(), path, ": read failed (", std::strerror(errno), ")");
  return ss.str();
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    PM_CHECK(fs::is_directory(dir, ec), dir, ": expected an output folder, got an existing file");
  } else {
    fs::create_directories(dir, ec);
    PM_CHECK(!ec, dir, ": could not create the folder (", ec.message(), ")");
  }
  PM_CHECK(::access(dir.c_str(), W_OK) == 0, dir, ": the folder is not writable");
}

}  // namespace pointmaml
