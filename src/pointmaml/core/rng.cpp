#include "pointmaml/core/rng.h"

#include <cmath>
#include <sstream>
#include <unordered_set>

#include "pointmaml/core/check.h"

namespace pointmaml {

int64_t Rng::uniform_int(int64_t n) {
  PM_CHECK(n > 0, "Rng::uniform_int: expected a positive range, got ", n);
  // Rejection sampling: portable across standard libraries, unlike uniform_int_distribution.
  const uint64_t un = static_cast<uint64_t>(n);
  const uint64_t limit = UINT64_MAX - UINT64_MAX % un;
  uint64_t x;
  do {
    x = engine_();
  } while (x >= limit);
  return static_cast<int64_t>(x % un);
}

int64_t Rng::uniform_int(int64_t lo, int64_t hi) {
  PM_CHECK(lo <= hi, "Rng::uniform_int: expected lo <= hi, got ", lo, " > ", hi);
  return lo + uniform_int(hi - lo + 1);
}

double Rng::uniform(double lo, double hi) {
  const double u = static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

double Rng::normal(double mean, double stddev) {
  // Box-Muller, portable (std::normal_distribution differs between libraries).
  double u1 = uniform();
  while (u1 <= 1e-300) u1 = uniform();
  const double u2 = uniform();
  return mean + stddev * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

std::vector<int64_t> Rng::choose(int64_t n, int64_t k) {
  PM_CHECK(k >= 0 && k <= n, "Rng::choose: expected 0 <= k <= n, got k=", k, " n=", n);
  std::vector<int64_t> out;
  out.reserve(static_cast<size_t>(k));
  if (k * 4 > n) {
    std::vector<int64_t> all(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
    // Partial Fisher-Yates.
    for (int64_t i = 0; i < k; ++i) {
      const int64_t j = i + uniform_int(n - i);
      std::swap(all[static_cast<size_t>(i)], all[static_cast<size_t>(j)]);
      out.push_back(all[static_cast<size_t>(i)]);
    }
    return out;
  }
  std::unordered_set<int64_t> seen;
  while (static_cast<int64_t>(out.size()) < k) {
    const int64_t j = uniform_int(n);
    if (seen.insert(j).second) out.push_back(j);
  }
  return out;
}

Rng Rng::derive(uint64_t seed, uint64_t index) {
  // splitmix64 of (seed, index): well-separated streams for neighbouring indices.
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return Rng(z ^ (z >> 31));
}

std::string Rng::state() const {
  std::ostringstream os;
  os << engine_;
  return os.str();
}

void Rng::set_state(const std::string& state) {
  std::istringstream is(state);
  is >> engine_;
  PM_CHECK(!is.fail(), "Rng::set_state: expected a saved mt19937_64 state, got ", state.size(),
           " unreadable characters");
}

}  // namespace pointmaml
