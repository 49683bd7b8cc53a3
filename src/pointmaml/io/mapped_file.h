#pragma once
// A whole file mapped read-only into memory: the binary readers (LAS, E57) decode in place, with no
// copy and no per-read system call.
#include <cstddef>
#include <cstdint>
#include <string>

namespace pointmaml {

class MappedFile {
 public:
  /// Maps `path`; Error naming the path and the reason when it cannot be opened or mapped.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace pointmaml
