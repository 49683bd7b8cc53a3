#pragma once
// The one seeded generator every random choice goes through; its state can be saved for exact resume.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace pointmaml {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) : engine_(seed) {}

  /// Uniform integer in [0, n); n must be positive.
  int64_t uniform_int(int64_t n);
  /// Uniform integer in [lo, hi].
  int64_t uniform_int(int64_t lo, int64_t hi);
  double uniform(double lo = 0.0, double hi = 1.0);
  double normal(double mean = 0.0, double stddev = 1.0);
  bool bernoulli(double p) { return uniform() < p; }
  uint64_t next_u64() { return engine_(); }

  template <typename T>
  void shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[uniform_int(static_cast<int64_t>(i))]);
  }
  /// k distinct indices of [0, n) in random order (k <= n).
  std::vector<int64_t> choose(int64_t n, int64_t k);

  /// A child generator for substream `index` (e.g. one per room), independent of draw order.
  static Rng derive(uint64_t seed, uint64_t index);

  std::string state() const;
  void set_state(const std::string& state);

 private:
  std::mt19937_64 engine_;
};

}  // namespace pointmaml
