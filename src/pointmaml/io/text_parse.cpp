#include "pointmaml/io/text_parse.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/core/thread_pool.h"

namespace pointmaml {

namespace detail {

void* allocate_large(size_t bytes) {
  void* p = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  ::madvise(p, bytes, MADV_HUGEPAGE);  // best effort: fails harmlessly where THP is off
  return p;
}

void free_large(void* p, size_t bytes) { ::munmap(p, bytes); }

namespace {
std::atomic<int> simd_limit{2};
}

int text_parse_simd() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const int cpu = [] {
    if (!(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") &&
          __builtin_cpu_supports("popcnt")))
      return 0;
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                   __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq")
               ? 2
               : 1;
  }();
  return std::min(cpu, simd_limit.load(std::memory_order_relaxed));
#else
  return 0;
#endif
}

int limit_text_parse_simd(int level) { return simd_limit.exchange(level); }

}  // namespace detail

void TextParseReport::add(const TextParseReport& other) {
  lines += other.lines;
  points += other.points;
  repaired += other.repaired;
  skipped += other.skipped;
  warnings.insert(warnings.end(), other.warnings.begin(), other.warnings.end());
}

namespace {

// m · 10^-k in double (m < 2^53 exact, one rounding each) then rounded to float: a multiply, not a
// divide (4x the latency); for the short decimals of point clouds the double error is far below
// the distance to a float rounding boundary, so the float equals the correctly rounded one.
constexpr double kNegPow10[] = {1e0,  1e-1, 1e-2,  1e-3,  1e-4,  1e-5,  1e-6,  1e-7,
                                1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14, 1e-15};
constexpr int kFastDigits = 15;

inline bool is_digit(char c) { return static_cast<unsigned>(c - '0') < 10u; }
inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }
inline bool is_control(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u < 0x20 && c != '\t' && c != '\r' && c != '\n') || u == 0x7f;
}

// A short printable excerpt of a line for messages: control and non-ASCII bytes as \xNN.
std::string excerpt(const char* b, const char* e) {
  std::string out;
  const size_t kMax = 60;
  for (const char* p = b; p < e && out.size() < kMax; ++p) {
    const auto u = static_cast<unsigned char>(*p);
    if (u >= 0x20 && u < 0x7f) {
      out += *p;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    }
  }
  if (e - b > static_cast<std::ptrdiff_t>(kMax)) out += cat("... (", e - b, " bytes)");
  return out;
}

struct Problem {
  int64_t line = 0;  // chunk-local until merged
  std::string message;
};

struct Chunk {
  const char* begin = nullptr;  // [begin, end), end[-1] == '\n' when non-empty
  const char* end = nullptr;
  const char* hard_end = nullptr;  // end of the readable memory (>= end)
  FloatBuffer values;
  int64_t rows = 0, lines = 0, newlines = 0, repaired = 0, skipped = 0;
  std::vector<Problem> problems;  // the first max_warnings of this chunk
};

class LineParser {
 public:
  LineParser(const TextParseOptions& o, int columns) : o_(o), columns_(columns) {
    // Float bounds equivalent to the double ones for float values: the smallest float >= lo
    // and the largest <= hi, so that the hot loops compare in registers.
    // Padded by 4 for the vector comparisons.
    lo_.assign(static_cast<size_t>(std::max(columns, 0)) + 4, -std::numeric_limits<float>::infinity());
    hi_.assign(lo_.size(), std::numeric_limits<float>::infinity());
    for (const auto& r : o.ranges) {
      if (r.column < 0 || r.column >= columns) continue;
      float lo = static_cast<float>(r.lo), hi = static_cast<float>(r.hi);
      if (static_cast<double>(lo) < r.lo) lo = std::nextafter(lo, std::numeric_limits<float>::infinity());
      if (static_cast<double>(hi) > r.hi) hi = std::nextafter(hi, -std::numeric_limits<float>::infinity());
      auto& l = lo_[static_cast<size_t>(r.column)];
      auto& h = hi_[static_cast<size_t>(r.column)];
      l = std::max(l, lo);
      h = std::min(h, hi);
    }
  }
  const float* lo() const { return lo_.data(); }
  const float* hi() const { return hi_.data(); }

  // Result of one tokenisation of a line into numbers.
  struct Eval {
    bool ok = true;      // every token a finite number
    int64_t count = 0;   // tokens seen
    std::string reason;  // first problem when !ok
  };

  enum class Mode { kPlain, kDropControl, kSplitControl };

  // Tokenises [b, e) and parses up to `columns_` numbers into out (columns_ == 0: up to out_cap).
  Eval evaluate(const char* b, const char* e, Mode mode, float* out, int64_t out_cap) const {
    Eval r;
    std::string tok;
    const char* p = b;
    for (;;) {
      tok.clear();
      while (p < e && (is_blank(*p) || (mode == Mode::kSplitControl && is_control(*p)))) ++p;
      if (p >= e) break;
      while (p < e && !is_blank(*p) && !(mode == Mode::kSplitControl && is_control(*p))) {
        if (!(mode == Mode::kDropControl && is_control(*p))) tok += *p;
        ++p;
      }
      if (tok.empty()) continue;  // only control characters, dropped
      float v = 0;
      if (r.ok) {
        std::string why;
        if (!parse_token(tok, &v, &why)) {
          r.ok = false;
          r.reason = cat("field ", r.count + 1, ": ", why);
        }
      }
      if (r.ok && r.count < out_cap) out[r.count] = v;
      ++r.count;
    }
    return r;
  }

  bool count_ok(int64_t count) const {
    if (columns_ == 0) return count >= 1;
    return count == columns_ || (o_.allow_extra_columns && count > columns_);
  }

  std::string count_problem(int64_t count) const {
    return cat("expected ", columns_, o_.allow_extra_columns ? " or more" : "", " numbers, got ", count);
  }

  bool in_ranges(const float* row) const {
    bool ok = true;
    for (int c = 0; c < columns_; ++c)
      ok &= row[c] >= lo_[static_cast<size_t>(c)] && row[c] <= hi_[static_cast<size_t>(c)];
    return ok;
  }

  // Empty string when the row respects the column ranges.
  std::string range_problem(const float* row) const {
    for (const auto& r : o_.ranges) {
      if (r.column >= columns_) continue;
      const float v = row[r.column];
      if (!(v >= r.lo && v <= r.hi))
        return cat("field ", r.column + 1, ": expected a value in ", r.lo, "..", r.hi, ", got ", v);
    }
    return {};
  }

  enum class Status { kBlank, kOk, kRepaired, kBad };

  // The careful path for a line the fast path did not accept: [b, e) excludes the '\n'.
  Status parse_line(const char* b, const char* e, float* out, std::string* message, int64_t* count = nullptr) const {
    const char* ctl = std::find_if(b, e, is_control);
    const int64_t cap = columns_ > 0 ? columns_ : kMaxInfer;
    if (ctl == e) {
      const Eval r = evaluate(b, e, Mode::kPlain, out, cap);
      if (count) *count = r.count;
      if (r.count == 0) return Status::kBlank;
      if (!r.ok) {
        *message = cat("skipped: ", r.reason);
      } else if (!count_ok(r.count)) {
        *message = cat("skipped: ", count_problem(r.count));
      } else if (const std::string rp = range_problem(out); !rp.empty()) {
        *message = cat("skipped: ", rp);
      } else {
        return Status::kOk;
      }
      *message += cat(" ('", excerpt(b, e), "')");
      return Status::kBad;
    }
    // A control character: try it as noise inside a number, then as a lost separator.
    const int64_t n = columns_ > 0 ? columns_ : kMaxInfer;
    std::vector<float> drop(static_cast<size_t>(n)), split(static_cast<size_t>(n));
    const Eval a = evaluate(b, e, Mode::kDropControl, drop.data(), n);
    const Eval s = evaluate(b, e, Mode::kSplitControl, split.data(), n);
    auto accept = [&](const Eval& r, const std::vector<float>& v) {
      return r.ok && count_ok(r.count) && range_problem(v.data()).empty();
    };
    const bool ok_a = accept(a, drop), ok_s = accept(s, split);
    const int64_t kept = std::min<int64_t>(n, std::max(a.count, s.count));
    const bool same =
        ok_a && ok_s && a.count == s.count && std::equal(drop.begin(), drop.begin() + kept, split.begin());
    const std::string code = excerpt(ctl, ctl + 1);
    if ((ok_a && !ok_s) || same) {
      std::copy(drop.begin(), drop.begin() + std::min<int64_t>(n, a.count), out);
      if (count) *count = a.count;
      *message = cat("repaired: removed the control character ", code, " ('", excerpt(b, e), "')");
      return Status::kRepaired;
    }
    if (ok_s && !ok_a) {
      std::copy(split.begin(), split.begin() + std::min<int64_t>(n, s.count), out);
      if (count) *count = s.count;
      *message = cat("repaired: read the control character ", code, " as a separator ('", excerpt(b, e), "')");
      return Status::kRepaired;
    }
    if (count) *count = 0;
    auto why = [&](const Eval& r, const std::vector<float>& v) {
      if (!r.ok) return r.reason;
      if (!count_ok(r.count)) return count_problem(r.count);
      return range_problem(v.data());
    };
    if (a.count == 0 && s.count == 0) {
      *message = cat("skipped: a line of control characters only ('", excerpt(b, e), "')");
    } else if (ok_a && ok_s) {
      *message = cat("skipped: the control character ", code, " makes the line ambiguous ('", excerpt(b, e), "')");
    } else {
      *message = cat("skipped: the control character ", code, " cannot be repaired (removed: ", why(a, drop),
                     "; as a separator: ", why(s, split), ") ('", excerpt(b, e), "')");
    }
    return Status::kBad;
  }

  static constexpr int64_t kMaxInfer = 4096;

 private:
  // Strict number syntax: [+-] digits [. digits] [e [+-] digits]; no hex, no nan/inf.
  static bool parse_token(const std::string& t, float* v, std::string* why) {
    const char* p = t.data();
    const char* e = p + t.size();
    const char* s = p;
    if (p < e && (*p == '+' || *p == '-')) ++p;
    const char* num = p;
    int digits = 0;
    while (p < e && is_digit(*p)) ++p, ++digits;
    if (p < e && *p == '.') {
      ++p;
      while (p < e && is_digit(*p)) ++p, ++digits;
    }
    bool valid = digits > 0;
    if (valid && p < e && (*p == 'e' || *p == 'E')) {
      ++p;
      if (p < e && (*p == '+' || *p == '-')) ++p;
      int exp_digits = 0;
      while (p < e && is_digit(*p)) ++p, ++exp_digits;
      valid = exp_digits > 0;
    }
    if (!valid || p != e) {
      std::string low;
      for (const char* q = num; q < e; ++q) low += static_cast<char>(std::tolower(static_cast<unsigned char>(*q)));
      if (low == "nan" || low == "inf" || low == "infinity")
        *why = cat("expected a finite number, got '", excerpt(s, e), "'");
      else
        *why = cat("expected a number, got '", excerpt(s, e), "'");
      return false;
    }
    double d = 0;
    const char* from = *s == '+' ? s + 1 : s;
    const auto r = std::from_chars(from, e, d);
    const float f = static_cast<float>(d);
    if (r.ec != std::errc() || !std::isfinite(f)) {
      *why = cat("expected a number within float range, got '", excerpt(s, e), "'");
      return false;
    }
    *v = f;
    return true;
  }

  const TextParseOptions& o_;
  int columns_;
  std::vector<float> lo_, hi_;  // per column; infinite where unconstrained
};

constexpr uint64_t kPow10Int[] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000};
constexpr float kPow10Float[] = {1e0f, 1e1f, 1e2f, 1e3f, 1e4f, 1e5f, 1e6f, 1e7f};

inline uint64_t load_u64(const char* p) {
  uint64_t x;
  std::memcpy(&x, p, sizeof x);
  return x;
}

// SWAR digit handling (little-endian: the first character is the lowest byte). Number of leading
// digit bytes among the 8 at p (8: all digits); t gets each byte minus '0'. A byte below '0'
// borrows from the bytes after it, never from those before, so the count stays exact.
inline int leading_digits(const char* p, uint64_t* t) {
  *t = load_u64(p) - 0x3030303030303030ULL;
  const uint64_t non_digit = (*t | (*t + 0x7676767676767676ULL)) & 0x8080808080808080ULL;
  return non_digit ? __builtin_ctzll(non_digit) >> 3 : 8;
}

// Value of the first n (1..7) digits in t: shifted so that the dropped bytes become leading
// zeros, then combined pairwise (fast_float's eight-digit reduction).
inline uint64_t swar_value(uint64_t t, int n) {
  uint64_t v = t << (64 - 8 * n);
  v = v * 10 + (v >> 8);
  return (((v & 0x000000FF000000FFULL) * 0x000F424000000064ULL) +
          (((v >> 16) & 0x000000FF000000FFULL) * 0x0000271000000001ULL)) >>
         32;
}

// Signs are random in point clouds: a branch on them mispredicts half the time.
inline float with_sign(float v, bool neg) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  bits |= static_cast<uint32_t>(neg) << 31;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

inline bool is_end_of_number(char c) { return c == ' ' || c == '\n' || c == '\t' || c == '\r'; }

// One number at p, one byte at a time; stops at the line's '\n' at the latest.
inline bool scalar_number(const char*& p, float* out) {
  const char* q = p;
  const bool neg = *q == '-';
  q += (*q == '-') | (*q == '+');
  const char* const s = q;
  uint64_t m = 0;
  while (is_digit(*q)) m = m * 10 + static_cast<uint64_t>(*q++ - '0');
  int digits = static_cast<int>(q - s);
  int frac = 0;
  if (*q == '.') {
    const char* const f = ++q;
    while (is_digit(*q)) m = m * 10 + static_cast<uint64_t>(*q++ - '0');
    frac = static_cast<int>(q - f);
    digits += frac;
  }
  if (digits == 0 || digits > kFastDigits || !is_end_of_number(*q)) return false;
  const double v = static_cast<double>(static_cast<int64_t>(m)) * kNegPow10[frac];
  *out = static_cast<float>(neg ? -v : v);
  p = q;
  return true;
}

// One number at p, 8 bytes at a time; false when the careful parser must look at the line
// (exponent, control character, garbage). hard_end: the last byte that may be loaded, plus one.
inline bool fast_number(const char*& p, const char* hard_end, float* out) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
  const char* q = p;
  const bool neg = *q == '-';
  q += (*q == '-') | (*q == '+');
  if (hard_end - q < 16) return scalar_number(p, out);
  uint64_t t;
  const int int_len = leading_digits(q, &t);
  if (int_len == 8) return scalar_number(p, out);
  uint64_t m = int_len ? swar_value(t, int_len) : 0;
  q += int_len;
  int frac = 0;
  if (*q == '.') {
    ++q;
    frac = leading_digits(q, &t);
    if (frac == 8) return scalar_number(p, out);
    if (frac) m = m * kPow10Int[frac] + swar_value(t, frac);
    q += frac;
  }
  if (int_len + frac == 0 || !is_end_of_number(*q)) return false;
  *out = with_sign(static_cast<float>(static_cast<double>(static_cast<int64_t>(m)) * kNegPow10[frac]), neg);
  p = q;
  return true;
#else
  (void)hard_end;
  return scalar_number(p, out);
#endif
}

#if defined(__SSE2__) && defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define PM_TEXT_PARSE_SIMD 1

inline uint64_t movemask64(const __m128i (&m)[4]) {
  uint64_t bits = 0;
  for (int k = 0; k < 4; ++k) bits |= static_cast<uint64_t>(static_cast<uint32_t>(_mm_movemask_epi8(m[k]))) << (16 * k);
  return bits;
}

// Byte classes of 64 bytes as bit masks (bit i: byte i). The lines inside are parsed from the
// masks: every field's start, end and dot come from bit operations, not from parsing the field
// before it (that chain of dependent loads, not arithmetic, limits a field-by-field parser),
// and one set of masks serves the two or so lines a window holds.
struct Window {
  const char* at;
  uint64_t nl, space, number, dot, minus;  // number: digit, '.' or '-'

  explicit Window(const char* p) : at(p) {
    __m128i nl_v[4], space_v[4], number_v[4], dot_v[4], minus_v[4];
    for (int k = 0; k < 4; ++k) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * k));
      const __m128i d = _mm_sub_epi8(v, _mm_set1_epi8('0'));
      nl_v[k] = _mm_cmpeq_epi8(v, _mm_set1_epi8('\n'));
      space_v[k] = _mm_cmpeq_epi8(v, _mm_set1_epi8(' '));
      dot_v[k] = _mm_cmpeq_epi8(v, _mm_set1_epi8('.'));
      minus_v[k] = _mm_cmpeq_epi8(v, _mm_set1_epi8('-'));
      number_v[k] =
          _mm_or_si128(_mm_cmpeq_epi8(_mm_min_epu8(d, _mm_set1_epi8(9)), d), _mm_or_si128(dot_v[k], minus_v[k]));
    }
    nl = movemask64(nl_v);
    space = movemask64(space_v);
    number = movemask64(number_v);
    dot = movemask64(dot_v);
    minus = movemask64(minus_v);
  }

  // The line of bytes [a, b) (b: its '\n'). 1: `columns` numbers in out; 0: blank; -1: anything
  // else (tabs, '+', exponents, defects, another count: the field path decides).
  int line(int a, int b, float* out, int columns, const float* lo, const float* hi) const {
    if (b > a && at[b - 1] == '\r') --b;  // CRLF
    const uint64_t span_bits = ((uint64_t{1} << b) - 1) & ~((uint64_t{1} << a) - 1);
    if (span_bits & ~(space | number)) return -1;
    const uint64_t tok = number & span_bits;
    if (tok == 0) return 0;
    uint64_t starts = tok & ~(tok << 1), ends = tok & ~(tok >> 1);
    if (minus & tok & ~starts) return -1;
    // Exactly `columns` fields: a start for each (a popcount would be a libgcc call on x86-64
    // without -mpopcnt, 1.5% of `prepare`), none left after.
    for (int i = 0; i < columns; ++i) {
      if (starts == 0) return -1;
      const int s = __builtin_ctzll(starts);
      const int e = __builtin_ctzll(ends);  // the field's last byte
      starts &= starts - 1;
      ends &= ends - 1;
      const bool neg = (minus >> s) & 1;
      const int ds = s + static_cast<int>(neg);
      const uint64_t field = ((uint64_t{2} << e) - 1) & ~((uint64_t{1} << ds) - 1);
      const uint64_t dm = dot & field;
      if (dm & (dm - 1)) return -1;
      const int int_end = dm ? __builtin_ctzll(dm) : e + 1;
      const int int_len = int_end - ds;
      const int frac = dm ? e - int_end : 0;
      if (int_len + frac == 0 || int_len > 7 || frac > 7) return -1;
      if (e - ds < 8) {
        // The whole field in one load: the digits after the dot move down one byte over it
        // (before subtracting '0', so that the dot cannot borrow from them). At most 7 digits:
        // m and 10^frac are exact floats, so one IEEE division gives the correctly rounded value.
        const uint64_t x = load_u64(at + ds);
        const uint64_t low = (uint64_t{1} << (8 * int_len)) - 1;
        const auto m = static_cast<int32_t>(
            swar_value((frac ? (x & low) | ((x >> 8) & ~low) : x) - 0x3030303030303030ULL, int_len + frac));
        out[i] = with_sign(static_cast<float>(m) / kPow10Float[frac], neg);  // "-0" is -0.0, as strtof reads it
      } else {
        uint64_t m = int_len ? swar_value(load_u64(at + ds) - 0x3030303030303030ULL, int_len) : 0;
        if (frac) m = m * kPow10Int[frac] + swar_value(load_u64(at + int_end + 1) - 0x3030303030303030ULL, frac);
        out[i] = with_sign(static_cast<float>(static_cast<double>(static_cast<int64_t>(m)) * kNegPow10[frac]), neg);
      }
    }
    if (starts != 0) return -1;
    // Ranges, four columns at a time (lo/hi are padded; lanes past the row are not looked at).
    for (int c = 0; c < columns; c += 4) {
      const __m128 v = _mm_loadu_ps(out + c);
      const __m128 good = _mm_and_ps(_mm_cmpge_ps(v, _mm_loadu_ps(lo + c)), _mm_cmple_ps(v, _mm_loadu_ps(hi + c)));
      const int lanes = columns - c >= 4 ? 0xF : (1 << (columns - c)) - 1;
      if ((_mm_movemask_ps(good) & lanes) != lanes) return -1;
    }
    return 1;
  }
};
#endif

// Where a chunk's parse stands: rows kept, non-blank lines, and newlines passed (line_no is the
// chunk-local number of the line being parsed).
struct ChunkProgress {
  int64_t rows = 0, lines = 0, line_no = 0;
};

#ifdef PM_TEXT_PARSE_SIMD
// The lines inside the 64-byte window at p (none of the next chunk's) while the window path takes
// them; returns the bytes they span, *stopped when a line is left to the field path.
inline int window_lines(const char* p, const char* end, int columns, const LineParser& slow, float* base,
                        ChunkProgress& n, bool* stopped) {
  const Window w(p);
  uint64_t nls = w.nl;
  if (end - p < 64) nls &= (uint64_t{1} << (end - p)) - 1;  // the next chunk's lines are not ours
  int a = 0;
  while (nls) {
    const int b = __builtin_ctzll(nls);
    nls &= nls - 1;
    float* const out = base + n.rows * columns;
    const int r = w.line(a, b, out, columns, slow.lo(), slow.hi());
    if (r < 0) {
      *stopped = true;
      break;
    }
    ++n.line_no;
    n.rows += r;
    n.lines += r;
    a = b + 1;
  }
  return a;
}
#endif

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PM_TEXT_PARSE_AVX2 1
#define PM_AVX2 __attribute__((target("avx2,bmi,bmi2,popcnt")))
#define PM_AVX512 __attribute__((target("avx2,bmi,bmi2,popcnt,avx512f,avx512bw,avx512vl,avx512dq")))

// Eight fields at a time with AVX2: each field's first 8 bytes in a 64-bit lane, converted in the
// lanes (no per-field scalar chain); lines whose every field is at most 7 bytes of [-]digits[.digits]
// (S3DIS's "-15.609 39.505 2.104 71 64 54"). Anything else goes to the paths above.

// The low halves of the 64-bit lanes of v[0] then v[1], in order, as eight 32-bit lanes.
PM_AVX2 inline __m256i low_halves(const __m256i (&v)[2]) {
  const __m256i even = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
  return _mm256_permute2x128_si256(_mm256_permutevar8x32_epi32(v[0], even), _mm256_permutevar8x32_epi32(v[1], even),
                                   0x20);
}

// The values of the fields whose 8-byte lanes are in a and b; false when a lane is no such field.
PM_AVX2 inline bool convert_lanes(__m256i a, __m256i b, float* out) {
  const __m256i ones = _mm256_set1_epi64x(-1);
  const __m256i zero = _mm256_setzero_si256();
  __m256i lanes[2] = {a, b};
  __m256i value[2], frac[2], neg[2], bad = zero;
  for (int h = 0; h < 2; ++h) {
    __m256i x = lanes[h];
    // A leading '-' becomes a leading '0' (the sign is put back at the end).
    neg[h] = _mm256_cmpeq_epi64(_mm256_and_si256(x, _mm256_set1_epi64x(0xFF)), _mm256_set1_epi64x('-'));
    x = _mm256_xor_si256(x, _mm256_and_si256(neg[h], _mm256_set1_epi64x('-' ^ '0')));
    const __m256i t = _mm256_sub_epi8(x, _mm256_set1_epi8('0'));
    const __m256i digit = _mm256_cmpeq_epi8(_mm256_min_epu8(t, _mm256_set1_epi8(9)), t);
    const __m256i dot = _mm256_cmpeq_epi8(x, _mm256_set1_epi8('.'));
    // The field: the bytes before its first byte that is neither a digit nor a dot.
    const __m256i other = _mm256_andnot_si256(_mm256_or_si256(digit, dot), ones);
    bad = _mm256_or_si256(bad, _mm256_cmpeq_epi64(other, zero));  // no end within 8 bytes
    const __m256i field =
        _mm256_sub_epi64(_mm256_and_si256(other, _mm256_sub_epi64(zero, other)), _mm256_set1_epi64x(1));
    // At most one dot; the digits after it move down one byte over it.
    const __m256i dots = _mm256_and_si256(dot, field);
    const __m256i first_dot = _mm256_and_si256(dots, _mm256_sub_epi64(zero, dots));
    const __m256i rest = _mm256_andnot_si256(_mm256_sub_epi64(_mm256_slli_epi64(first_dot, 8), first_dot), dots);
    bad = _mm256_or_si256(bad, _mm256_xor_si256(_mm256_cmpeq_epi64(rest, zero), ones));
    const __m256i before = _mm256_sub_epi64(first_dot, _mm256_set1_epi64x(1));  // all ones without a dot
    const __m256i digits_at =
        _mm256_or_si256(_mm256_and_si256(field, before), _mm256_andnot_si256(before, _mm256_srli_epi64(field, 8)));
    const __m256i d = _mm256_and_si256(
        _mm256_or_si256(_mm256_and_si256(t, before), _mm256_andnot_si256(before, _mm256_srli_epi64(t, 8))), digits_at);
    const __m256i one_byte = _mm256_set1_epi8(1);
    const __m256i count = _mm256_sad_epu8(_mm256_and_si256(digits_at, one_byte), zero);
    bad = _mm256_or_si256(bad, _mm256_cmpeq_epi64(_mm256_add_epi64(count, neg[h]), zero));  // a digit besides the sign
    frac[h] = _mm256_sad_epu8(_mm256_andnot_si256(before, _mm256_and_si256(digits_at, one_byte)), zero);
    // Right-aligned (leading zero bytes), then fast_float's eight-digit reduction in the lanes.
    const __m256i r = _mm256_sllv_epi64(d, _mm256_sub_epi64(_mm256_set1_epi64x(64), _mm256_slli_epi64(count, 3)));
    const __m256i pairs = _mm256_maddubs_epi16(r, _mm256_set1_epi16(0x010A));
    const __m256i quads = _mm256_madd_epi16(pairs, _mm256_set1_epi32(0x00010064));
    value[h] = _mm256_add_epi64(_mm256_mul_epu32(quads, _mm256_set1_epi64x(10000)), _mm256_srli_epi64(quads, 32));
  }
  const __m256i m = low_halves(value), f = low_halves(frac), s = low_halves(neg);
  // At most 7 digits: m and 10^frac are exact floats, one division rounds correctly.
  const __m256 pow10 = _mm256_setr_ps(1e0f, 1e1f, 1e2f, 1e3f, 1e4f, 1e5f, 1e6f, 1e7f);
  __m256 v = _mm256_div_ps(_mm256_cvtepi32_ps(m), _mm256_permutevar8x32_ps(pow10, f));
  v = _mm256_or_ps(v, _mm256_castsi256_ps(_mm256_and_si256(s, _mm256_set1_epi32(INT32_MIN))));
  _mm256_storeu_ps(out, v);
  return _mm256_testz_si256(bad, bad);
}

PM_AVX2 inline uint64_t bits64(__m256i lo, __m256i hi) {
  return static_cast<uint64_t>(static_cast<uint32_t>(_mm256_movemask_epi8(lo))) |
         static_cast<uint64_t>(static_cast<uint32_t>(_mm256_movemask_epi8(hi))) << 32;
}

PM_AVX2 inline __m256i digit_or_dot(__m256i v) {
  const __m256i t = _mm256_sub_epi8(v, _mm256_set1_epi8('0'));
  return _mm256_or_si256(_mm256_cmpeq_epi8(_mm256_min_epu8(t, _mm256_set1_epi8(9)), t),
                         _mm256_cmpeq_epi8(v, _mm256_set1_epi8('.')));
}

// The first 8 bytes of the fields at p + field[0..4), one 64-bit lane each.
PM_AVX2 inline __m256i four_lanes(const char* p, const uint32_t* field) {
  auto lane = [&](int i) { return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + field[i])); };
  return _mm256_setr_m128i(_mm_unpacklo_epi64(lane(0), lane(1)), _mm_unpacklo_epi64(lane(2), lane(3)));
}

// The fields at p + field[0..fields) (padded to a multiple of 8) into out, eight at a time;
// returns how many converted before a group holding a field of another form.
PM_AVX2 int convert_fields_avx2(const char* p, const uint32_t* field, int fields, float* out) {
  for (int g = 0; g < fields; g += 8)
    if (!convert_lanes(four_lanes(p, field + g), four_lanes(p, field + g + 4), out + g)) return g;
  return fields;
}

// As convert_lanes, the eight lanes in one AVX-512 register (half the instructions). GCC 12 warns
// inside its own AVX-512 headers (their _mm512_undefined_epi32() placeholders): not our values.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
PM_AVX512 inline bool convert_lanes_avx512(__m512i x, float* out) {
  const __m512i zero = _mm512_setzero_si512();
  const __m512i one = _mm512_set1_epi64(1);
  const __mmask8 neg = _mm512_cmpeq_epi64_mask(_mm512_and_si512(x, _mm512_set1_epi64(0xFF)), _mm512_set1_epi64('-'));
  x = _mm512_mask_xor_epi64(x, neg, x, _mm512_set1_epi64('-' ^ '0'));
  const __m512i t = _mm512_sub_epi8(x, _mm512_set1_epi8('0'));
  const __mmask64 digit = _mm512_cmple_epu8_mask(t, _mm512_set1_epi8(9));
  const __mmask64 dot_k = _mm512_cmpeq_epi8_mask(x, _mm512_set1_epi8('.'));
  const __m512i other = _mm512_movm_epi8(~(digit | dot_k));
  __mmask8 bad = _mm512_cmpeq_epi64_mask(other, zero);
  const __m512i field = _mm512_sub_epi64(_mm512_and_si512(other, _mm512_sub_epi64(zero, other)), one);
  const __m512i dots = _mm512_and_si512(_mm512_movm_epi8(dot_k), field);
  const __m512i first_dot = _mm512_and_si512(dots, _mm512_sub_epi64(zero, dots));
  const __m512i rest = _mm512_andnot_si512(_mm512_sub_epi64(_mm512_slli_epi64(first_dot, 8), first_dot), dots);
  bad |= _mm512_cmpneq_epi64_mask(rest, zero);
  const __m512i before = _mm512_sub_epi64(first_dot, one);
  // before ? a : b, bit by bit (ternary logic 0xCA: the first operand picks the second or the third).
  const __m512i digits_at = _mm512_ternarylogic_epi64(before, field, _mm512_srli_epi64(field, 8), 0xCA);
  const __m512i d = _mm512_and_si512(_mm512_ternarylogic_epi64(before, t, _mm512_srli_epi64(t, 8), 0xCA), digits_at);
  const __m512i one_byte = _mm512_set1_epi8(1);
  const __m512i count = _mm512_sad_epu8(_mm512_and_si512(digits_at, one_byte), zero);
  bad |= _mm512_cmpeq_epi64_mask(_mm512_mask_sub_epi64(count, neg, count, one), zero);  // a digit besides the sign
  const __m512i frac = _mm512_sad_epu8(_mm512_andnot_si512(before, _mm512_and_si512(digits_at, one_byte)), zero);
  const __m512i r = _mm512_sllv_epi64(d, _mm512_sub_epi64(_mm512_set1_epi64(64), _mm512_slli_epi64(count, 3)));
  const __m512i pairs = _mm512_maddubs_epi16(r, _mm512_set1_epi16(0x010A));
  const __m512i quads = _mm512_madd_epi16(pairs, _mm512_set1_epi32(0x00010064));
  const __m512i value =
      _mm512_add_epi64(_mm512_mul_epu32(quads, _mm512_set1_epi64(10000)), _mm512_srli_epi64(quads, 32));
  const __m256 pow10 = _mm256_setr_ps(1e0f, 1e1f, 1e2f, 1e3f, 1e4f, 1e5f, 1e6f, 1e7f);
  const __m256 v = _mm256_div_ps(_mm256_cvtepi32_ps(_mm512_cvtepi64_epi32(value)),
                                 _mm256_permutevar8x32_ps(pow10, _mm512_cvtepi64_epi32(frac)));
  const __m256i bits = _mm256_castps_si256(v);
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out),
                      _mm256_mask_or_epi32(bits, neg, bits, _mm256_set1_epi32(INT32_MIN)));
  return bad == 0;
}

PM_AVX512 int convert_fields_avx512(const char* p, const uint32_t* field, int fields, float* out) {
  for (int g = 0; g < fields; g += 8) {
    // Eight scalar loads: AVX-512's gather was 1.9x slower here (a Zen VM).
    const __m512i x =
        _mm512_inserti64x4(_mm512_castsi256_si512(four_lanes(p, field + g)), four_lanes(p, field + g + 4), 1);
    if (!convert_lanes_avx512(x, out + g)) return g;
  }
  return fields;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// The vector path takes the text a segment at a time: first every field start and '\n' of the
// segment is indexed from 64-byte byte-class masks (no per-field branches), then each line is
// checked to hold `columns` fields, then the fields are converted eight at a time (AVX2 or AVX-512).
constexpr int kSegmentBytes = 4096;

struct SegmentIndex {
  uint32_t field[kSegmentBytes / 2 + 16];  // + 16: the unconditional writes past the count
  uint32_t line_end[kSegmentBytes + 8];    // offset of each '\n' (a blank line is one byte)
  int fields = 0, lines = 0;
};

// Appends the offsets of the set bits of `bits` (block at `base`) to out[count...]: the first
// `unrolled` are written whatever the count (past it: garbage the next block overwrites), so that
// the loop has no data-dependent exit for the usual counts (S3DIS: ~12 fields, 2 lines a block).
PM_AVX2 inline void flatten_bits(uint32_t* out, int& count, uint32_t base, uint64_t bits, int unrolled) {
  const int n = static_cast<int>(_mm_popcnt_u64(bits));
  uint32_t* o = out + count;
  for (int i = 0; i < unrolled; ++i, bits = _blsr_u64(bits)) o[i] = base + static_cast<uint32_t>(_tzcnt_u64(bits));
  for (int i = unrolled; i < n; ++i, bits = _blsr_u64(bits)) o[i] = base + static_cast<uint32_t>(_tzcnt_u64(bits));
  count += n;
}

// Indexes the whole 64-byte blocks from p on, up to `bytes` (the rest of each block masked off),
// stopping before a byte the AVX2 path does not take ('\r', tabs, '+', letters, a '-' inside a
// number).
PM_AVX2 inline void index_segment(const char* p, int bytes, SegmentIndex& ix) {
  uint64_t carry = 0;  // 1 when the previous block ends inside a number
  for (int b = 0; b < bytes; b += 64) {
    const __m256i v0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + b));
    const __m256i v1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + b + 32));
    const uint64_t valid = bytes - b >= 64 ? ~uint64_t{0} : (uint64_t{1} << (bytes - b)) - 1;
    const uint64_t nl =
        bits64(_mm256_cmpeq_epi8(v0, _mm256_set1_epi8('\n')), _mm256_cmpeq_epi8(v1, _mm256_set1_epi8('\n')));
    const uint64_t minus =
        bits64(_mm256_cmpeq_epi8(v0, _mm256_set1_epi8('-')), _mm256_cmpeq_epi8(v1, _mm256_set1_epi8('-')));
    const uint64_t number = minus | bits64(digit_or_dot(v0), digit_or_dot(v1));
    const uint64_t space =
        bits64(_mm256_cmpeq_epi8(v0, _mm256_set1_epi8(' ')), _mm256_cmpeq_epi8(v1, _mm256_set1_epi8(' ')));
    const uint64_t tok = number & valid;
    const uint64_t starts = tok & ~((tok << 1) | carry);
    const uint64_t stop = (~(number | space | nl) | (minus & tok & ~starts)) & valid;
    if (stop) {
      const uint64_t before = (stop & (0 - stop)) - 1;  // the bytes before the first such byte
      flatten_bits(ix.field, ix.fields, static_cast<uint32_t>(b), starts & before, 0);
      flatten_bits(ix.line_end, ix.lines, static_cast<uint32_t>(b), nl & before, 0);
      return;
    }
    flatten_bits(ix.field, ix.fields, static_cast<uint32_t>(b), starts, 16);
    flatten_bits(ix.line_end, ix.lines, static_cast<uint32_t>(b), nl & valid, 4);
    carry = tok >> 63;
  }
}

// The lines from p on while the vector path takes them (a line of another form, a row outside the
// ranges or the segment's end stops it), converted with AVX-512 when `avx512`; returns the bytes of
// the lines kept, 0 when the line at p is left to the paths above. out: room for the rows + 8 values.
PM_AVX2 inline int lines_avx2(const char* p, const char* end, const char* hard_end, int columns, const LineParser& slow,
                              float* out, ChunkProgress& n, bool ranges, bool avx512) {
  // Whole blocks must be readable, and each field's 8-byte lane after them.
  const std::ptrdiff_t readable = (hard_end - p - 8) & ~std::ptrdiff_t{63};
  const int bytes = static_cast<int>(std::min<std::ptrdiff_t>({end - p, kSegmentBytes, readable}));
  if (bytes <= 0) return 0;
  SegmentIndex ix;
  index_segment(p, bytes, ix);
  // Line i holds fields i·columns .. i·columns + columns - 1, and no other.
  int lines = 0;
  const uint32_t* f = ix.field;
  for (uint32_t prev = 0; lines < ix.lines && (lines + 1) * columns <= ix.fields; ++lines, f += columns) {
    const uint32_t nl = ix.line_end[lines];
    const bool after_previous = lines == 0 || f[0] > prev;
    const bool next_after = (lines + 1) * columns == ix.fields || f[columns] > nl;
    if (!(after_previous && f[columns - 1] < nl && next_after)) break;
    prev = nl;
  }
  const int fields = lines * columns;
  for (int i = fields; i < ((fields + 7) & ~7); ++i) ix.field[i] = ix.field[fields - 1];
  const int good =
      avx512 ? convert_fields_avx512(p, ix.field, fields, out) : convert_fields_avx2(p, ix.field, fields, out);
  lines = std::min(lines, good / columns);
  if (ranges)
    for (int r = 0; r < lines; ++r)
      if (!slow.in_ranges(out + r * columns)) lines = r;
  if (lines == 0) return 0;
  n.rows += lines;
  n.lines += lines;
  n.line_no += lines;
  return static_cast<int>(ix.line_end[lines - 1]) + 1;
}
#endif

// The numbers of the line at p, one field at a time, into out (the first `columns`); returns how
// many, p left at the line's '\n', or -1 when one needs the careful parser.
inline int fast_fields(const char*& p, const char* hard_end, float* out, int columns) {
  int col = 0;
  for (;;) {
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (*p == '\n') return col;
    float v;
    if (!fast_number(p, hard_end, &v)) return -1;
    if (col < columns) out[col] = v;
    ++col;
  }
}

// The line at ls, its '\n' at or after p, by the careful parser: counted, its problem kept while
// the chunk has room for one. Returns the next line's start.
inline const char* careful_line(const char* ls, const char* p, float* out, const LineParser& slow, size_t max_problems,
                                std::string& message, Chunk& c, ChunkProgress& n) {
  const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(c.end - p)));
  const auto status = slow.parse_line(ls, nl, out, &message);
  if (status == LineParser::Status::kBlank) return nl + 1;
  ++n.lines;
  if (status == LineParser::Status::kOk) {
    ++n.rows;
    return nl + 1;
  }
  if (status == LineParser::Status::kRepaired) {
    ++n.rows;
    ++c.repaired;
  } else {
    ++c.skipped;
  }
  if (c.problems.size() < max_problems) c.problems.push_back({n.line_no, message});
  return nl + 1;
}

// The hot loop: every state stops at '\n', so the chunk's final '\n' bounds byte reads, and
// hard_end bounds the 8-byte loads.
void parse_chunk(Chunk& c, int columns, const TextParseOptions& o, const LineParser& slow) {
  const size_t bytes = static_cast<size_t>(c.end - c.begin);
  // Each valid row takes at least 2 bytes per number (digit and separator or '\n').
  const size_t cap_rows = bytes / (2 * static_cast<size_t>(columns)) + 2;
  c.values.resize(cap_rows * static_cast<size_t>(columns) + 8);  // + 8: vector stores past the last row
  float* base = c.values.data();
  const bool extra = o.allow_extra_columns;
  const bool ranges = !o.ranges.empty();
  const size_t max_problems = static_cast<size_t>(std::max(0, o.max_warnings));
  const char* p = c.begin;
  const char* const end = c.end;
  const char* const hard_end = c.hard_end;
  ChunkProgress n;
  std::string message;
#ifdef PM_TEXT_PARSE_AVX2
  const int simd = detail::text_parse_simd();
  // Where the vector path is tried again after it left a line to the paths below: a segment on,
  // so that text it never takes (CRLF, tabs) does not pay a failed try per window (12% of it).
  const char* vector_from = p;
#endif
  while (p < end) {
#ifdef PM_TEXT_PARSE_AVX2
    if (simd > 0 && p >= vector_from && hard_end - p >= 80) {
      const int a = lines_avx2(p, end, hard_end, columns, slow, base + n.rows * columns, n, ranges, simd > 1);
      p += a;
      if (a > 0) continue;
      vector_from = p + kSegmentBytes;
    }
#endif
#ifdef PM_TEXT_PARSE_SIMD
    // Windows of 64 bytes (80 readable: field loads may pass the window by 8 bytes); a line the
    // window cannot take goes to the field path below.
    if (hard_end - p >= 80) {
      bool stopped = false;
      const int a = window_lines(p, end, columns, slow, base, n, &stopped);
      p += a;
      if (!stopped && a > 0) continue;
      if (p >= end) break;
    }
#endif
    const char* const ls = p;
    ++n.line_no;
    float* const out = base + n.rows * columns;
    const int col = fast_fields(p, hard_end, out, columns);
    if (col >= 0) {
      if (col == columns || (extra && col > columns)) {
        if (!ranges || slow.in_ranges(out)) {
          ++n.rows;
          ++n.lines;
          ++p;
          continue;
        }
      } else if (col == 0) {
        ++p;  // blank line
        continue;
      }
    }
    p = careful_line(ls, p, out, slow, max_problems, message, c, n);
  }
  c.rows = n.rows;
  c.lines = n.lines;
  c.newlines = n.line_no;
}

// The number of columns: that of the first line the careful parser accepts.
int infer_columns(const char* b, const char* e, const TextParseOptions& o) {
  const LineParser probe(o, 0);
  std::vector<float> row(static_cast<size_t>(LineParser::kMaxInfer));
  std::string message;
  for (const char* p = b; p < e;) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(e - p)));
    const char* le = nl ? nl : e;
    int64_t count = 0;
    const auto st = probe.parse_line(p, le, row.data(), &message, &count);
    if ((st == LineParser::Status::kOk || st == LineParser::Status::kRepaired) && count <= LineParser::kMaxInfer)
      return static_cast<int>(count);
    p = nl ? nl + 1 : e;
  }
  return 0;
}

}  // namespace

namespace {

constexpr size_t kPadding = 128;  // readable bytes after the data for whole-line loads

// The data cut at line ends; the last line without a final '\n' is copied with one appended.
struct Body {
  const char* end = nullptr;  // after the data's last '\n'
  std::string tail;           // the last line, '\n', then padding for whole-line loads
};

Body split_body(const char* data, size_t size) {
  Body body;
  body.end = data;
  if (size > 0) {
    const void* last = ::memrchr(data, '\n', size);
    body.end = last ? static_cast<const char*>(last) + 1 : data;
  }
  if (body.end < data + size) body.tail.assign(body.end, data + size).append(1, '\n').append(kPadding, '\0');
  return body;
}

// Chunks of whole lines, one per thread, then the tail's.
std::vector<Chunk> cut_chunks(const char* data, const Body& b, const char* readable_end, int workers) {
  std::vector<Chunk> chunks;
  const size_t body = static_cast<size_t>(b.end - data);
  // Chunks of at least 1 MB: smaller ones cost more in threads than they save.
  const int threads = std::max(1, std::min<int>(workers, static_cast<int>(body / (1 << 20)) + 1));
  const char* cut = data;
  for (int k = 0; k < threads; ++k) {
    const char* next =
        k + 1 == threads ? b.end : data + body / static_cast<size_t>(threads) * static_cast<size_t>(k + 1);
    if (next < cut) next = cut;
    if (next < b.end && next > data && next[-1] != '\n') {
      const void* nl = std::memchr(next, '\n', static_cast<size_t>(b.end - next));
      next = nl ? static_cast<const char*>(nl) + 1 : b.end;
    }
    if (next > cut) chunks.push_back({cut, next, readable_end, {}, 0, 0, 0, 0, 0, {}});
    cut = next;
  }
  if (!b.tail.empty())
    chunks.push_back({b.tail.data(),
                      b.tail.data() + b.tail.size() - kPadding,
                      b.tail.data() + b.tail.size(),
                      {},
                      0,
                      0,
                      0,
                      0,
                      0,
                      {}});
  return chunks;
}

// The chunks' counts summed, and their first max_warnings problems numbered by line of the text.
TextParseReport merge_counts(std::vector<Chunk>& chunks, int max_warnings, std::vector<Problem>* problems) {
  TextParseReport r;
  int64_t line_base = 0;
  for (auto& c : chunks) {
    r.lines += c.lines;
    r.points += c.rows;
    r.repaired += c.repaired;
    r.skipped += c.skipped;
    for (auto& pr : c.problems) {
      if (problems->size() >= static_cast<size_t>(std::max(0, max_warnings))) break;
      problems->push_back({pr.line + line_base, std::move(pr.message)});
    }
    line_base += c.newlines;
  }
  return r;
}

// Fails when the text has no valid line, or more bad ones than max_bad_fraction allows.
void check_valid_lines(const char* data, size_t size, const std::string& path, const TextParseOptions& o, int columns,
                       const TextParseReport& r, const std::vector<Problem>& problems) {
  const char* const end = data + size;
  const int shown_columns = columns > 0 ? columns : o.columns;
  const std::string expected = cat("lines of ", shown_columns > 0 ? cat(shown_columns) : std::string("numbers"),
                                   shown_columns > 0 ? " numbers" : "");
  const std::string first =
      problems.empty() ? std::string() : cat(" (line ", problems[0].line, ": ", problems[0].message, ")");
  if (columns == 0) {
    // No line of numbers to take the column count from: show the first line that has content.
    const char* p = std::find_if(data, end, [](char ch) { return !is_blank(ch) && ch != '\n'; });
    if (p != end) {
      const int64_t line = 1 + std::count(data, p, '\n');
      const char* ls = p;
      while (ls > data && ls[-1] != '\n') --ls;
      const char* le = std::find(p, end, '\n');
      fail(cat(path, ": expected lines of numbers, got none (line ", line, ": '", excerpt(ls, le), "')"));
    }
  }
  if (r.lines == 0)
    fail(cat(path, ": expected ", expected, ", got ", size == 0 ? "an empty file" : "no non-blank line"));
  if (columns == 0 || r.points == 0)
    fail(cat(path, ": expected ", expected, ", got no valid line among ", r.lines, first));
  if (static_cast<double>(r.skipped) > o.max_bad_fraction * static_cast<double>(r.lines))
    fail(cat(path, ": expected mostly valid ", expected, ", got ", r.skipped, " bad of ", r.lines, " lines", first,
             "; is this the right format?"));
}

// The problems kept, then how many more there were and the totals, as the report's warnings.
void add_warnings(const std::string& path, const std::vector<Problem>& problems, TextParseReport& r) {
  for (const auto& pr : problems) r.warnings.push_back(cat(path, ":", pr.line, ": ", pr.message));
  const int64_t defects = r.repaired + r.skipped;
  if (defects > 0) {
    if (defects > static_cast<int64_t>(problems.size()))
      r.warnings.push_back(
          cat(path, ": ", defects - static_cast<int64_t>(problems.size()), " more defective lines not shown"));
    r.warnings.push_back(cat(path, ": ", r.repaired, " repaired, ", r.skipped, " skipped of ", r.lines, " lines"));
  }
}

// The chunks' rows, in order, as one table (a single chunk's buffer is taken, not copied).
NumericTable gather_rows(std::vector<Chunk>& chunks, int columns, int64_t rows, int threads) {
  NumericTable t;
  t.columns = columns;
  t.rows = rows;
  if (chunks.size() == 1) {
    t.values = std::move(chunks[0].values);
    t.values.resize(static_cast<size_t>(t.rows * columns));
    return t;
  }
  t.values.resize(static_cast<size_t>(t.rows * columns));
  std::vector<size_t> offset(chunks.size() + 1, 0);
  for (size_t i = 0; i < chunks.size(); ++i) offset[i + 1] = offset[i] + static_cast<size_t>(chunks[i].rows * columns);
  parallel_for(static_cast<int64_t>(chunks.size()), resolve_threads(threads), [&](int64_t i) {
    const auto& c = chunks[static_cast<size_t>(i)];
    std::copy(c.values.begin(), c.values.begin() + static_cast<std::ptrdiff_t>(c.rows * columns),
              t.values.begin() + static_cast<std::ptrdiff_t>(offset[static_cast<size_t>(i)]));
  });
  return t;
}

// readable_end: where the memory after data + size ends (>= data + size).
NumericTable parse_impl(const char* data, size_t size, const char* readable_end, const std::string& path,
                        const TextParseOptions& o, TextParseReport* report) {
  PM_CHECK(o.columns >= 0, path, ": expected a column count >= 0, got ", o.columns);
  PM_CHECK(o.max_bad_fraction >= 0 && o.max_bad_fraction <= 1, path, ": expected max_bad_fraction in 0..1, got ",
           o.max_bad_fraction);
  PM_CHECK(data != nullptr || size == 0, path, ": no data");
  int columns = o.columns;
  if (columns == 0) columns = infer_columns(data, data + size, o);
  const Body body = split_body(data, size);
  std::vector<Chunk> chunks;
  if (columns > 0) {
    const int workers = resolve_threads(o.threads);
    chunks = cut_chunks(data, body, readable_end, workers);
    const LineParser slow(o, columns);
    parallel_for(static_cast<int64_t>(chunks.size()), workers,
                 [&](int64_t i) { parse_chunk(chunks[static_cast<size_t>(i)], columns, o, slow); });
  }
  std::vector<Problem> problems;
  TextParseReport r = merge_counts(chunks, o.max_warnings, &problems);
  check_valid_lines(data, size, path, o, columns, r, problems);
  add_warnings(path, problems, r);
  if (o.log_warnings)
    for (const auto& w : r.warnings) log::warn("{}", w);
  NumericTable t = gather_rows(chunks, columns, r.points, o.threads);
  if (report) report->add(r);
  return t;
}

}  // namespace

NumericTable parse_numeric_text(const char* data, size_t size, const std::string& path, const TextParseOptions& o,
                                TextParseReport* report) {
  return parse_impl(data, size, data + size, path, o, report);
}

NumericTable parse_numeric_file(const std::string& path, const TextParseOptions& options, TextParseReport* report) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  PM_CHECK(fd >= 0, path, ": could not open (", std::strerror(errno), ")");
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  PM_CHECK(::fstat(fd, &st) == 0, path, ": could not stat (", std::strerror(errno), ")");
  PM_CHECK(!S_ISDIR(st.st_mode), path, ": expected a text file, got a directory");
  PM_CHECK(S_ISREG(st.st_mode), path, ": expected a regular text file");
  const size_t size = static_cast<size_t>(st.st_size);
  // One read into a padded buffer (faster than mapping the pages on virtual machines), so that
  // whole-line loads can run to the last line; a missing final '\n' is supplied.
  std::vector<char, UninitializedAllocator<char>> buf(size + kPadding + 1);
  size_t got = 0;
  while (got < size) {
    const ssize_t r = ::read(fd, buf.data() + got, size - got);
    if (r < 0 && errno == EINTR) continue;
    PM_CHECK(r >= 0, path, ": read failed after ", got, " bytes (", std::strerror(errno), ")");
    if (r == 0) break;  // the file shrank while being read
    got += static_cast<size_t>(r);
  }
  size_t n = got;
  if (n > 0 && buf[n - 1] != '\n') buf[n++] = '\n';
  std::memset(buf.data() + n, 0, buf.size() - n);
  return parse_impl(buf.data(), n, buf.data() + buf.size(), path, options, report);
}

}  // namespace pointmaml
