#pragma once
// Fast parsing of whitespace-separated numeric text (S3DIS `x y z r g b` lines) from a whole-file
// buffer. Lines of short decimals (`-15.609 39.505 2.104 71 64 54`) go through a vector path chosen
// at run time: 4 KB segments indexed from byte-class masks, then eight fields converted at once
// with AVX-512 or AVX2 (2.0 / 1.6 GB/s on one core here); other lines, and CPUs without AVX2, take
// an SSE2 path of 64-byte windows (0.83 GB/s), then a field-by-field one. Numbers are parsed by hand
// (integer mantissa and a power-of-ten table); exotic forms (exponents, more than 15 digits) fall
// back to std::from_chars. Every path gives the float strtof gives. Defective lines are repaired
// when unambiguous (a control character inside a number) or skipped, each with a warning naming
// path:line; a file with no valid line, or too many bad ones, is an Error.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

namespace pointmaml {

namespace detail {
// Large blocks come from mmap with transparent huge pages: first-touch page faults cost more
// than the parsing itself on some virtual machines (16 us per 4 KB page measured).
void* allocate_large(size_t bytes);
void free_large(void* p, size_t bytes);
constexpr size_t kLargeBytes = size_t{4} << 20;

// The widest vector path the text parser takes: 0 SSE2 (any x86-64), 1 AVX2, 2 AVX-512 (what the
// CPU has, within the limit); limit_text_parse_simd returns the previous limit (tests and
// benchmarks compare the paths).
int text_parse_simd();
int limit_text_parse_simd(int level);
}  // namespace detail

/// Allocator whose resize() leaves values uninitialised: parse buffers are sized at an upper
/// bound of the row count, and only the pages actually written are ever touched.
template <typename T>
struct UninitializedAllocator {
  using value_type = T;
  UninitializedAllocator() = default;
  template <typename U>
  UninitializedAllocator(const UninitializedAllocator<U>&) {}
  T* allocate(size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes >= detail::kLargeBytes) return static_cast<T*>(detail::allocate_large(bytes));
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, size_t n) {
    const size_t bytes = n * sizeof(T);
    if (bytes >= detail::kLargeBytes) return detail::free_large(p, bytes);
    std::allocator<T>().deallocate(p, n);
  }
  template <typename U>
  void construct(U* p) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <typename U>
  bool operator==(const UninitializedAllocator<U>&) const {
    return true;
  }
  template <typename U>
  bool operator!=(const UninitializedAllocator<U>&) const {
    return false;
  }
};
using FloatBuffer = std::vector<float, UninitializedAllocator<float>>;

/// A value range a column must respect; rows outside it are defective (e.g. rgb 0..255).
struct ColumnRange {
  int column = 0;
  double lo = 0, hi = 0;
};

struct TextParseOptions {
  int columns = 6;                   // numbers per line; 0: take the count of the first valid line
  bool allow_extra_columns = false;  // lines with more numbers keep the first `columns`
  std::vector<ColumnRange> ranges;   // per-column value ranges (checked after parsing)
  double max_bad_fraction = 0.5;     // more skipped lines than this fraction of lines → Error
  int max_warnings = 20;             // warnings printed per file; the rest are only counted
  int threads = 1;                   // >1: the buffer is cut at line ends and parsed in parallel
  bool log_warnings = true;          // false: warnings only go into the report
};

struct TextParseReport {
  int64_t lines = 0;                  // non-blank lines
  int64_t points = 0;                 // rows kept
  int64_t repaired = 0;               // rows kept after removing a control character
  int64_t skipped = 0;                // rows dropped (each with a warning, printed up to max_warnings)
  std::vector<std::string> warnings;  // the printed warnings, then a summary line when any

  /// Adds another file's counts and warnings.
  void add(const TextParseReport& other);
};

/// Rows of numbers. values: [rows, columns] float32, row-major.
struct NumericTable {
  int64_t rows = 0;
  int columns = 0;
  FloatBuffer values;
  float at(int64_t row, int column) const { return values[static_cast<size_t>(row * columns + column)]; }
};

/// Parses `size` bytes of text; `path` only names the source in messages. Blank lines are
/// ignored; CRLF, tabs, trailing spaces and a missing final newline are fine.
NumericTable parse_numeric_text(const char* data, size_t size, const std::string& path,
                                const TextParseOptions& options = {}, TextParseReport* report = nullptr);

/// Reads the whole file in one go (into a padded buffer, so whole-line loads reach the last line)
/// and parses it; Error naming the path when it cannot be read.
NumericTable parse_numeric_file(const std::string& path, const TextParseOptions& options = {},
                                TextParseReport* report = nullptr);

}  // namespace pointmaml
