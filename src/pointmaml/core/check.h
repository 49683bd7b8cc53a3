#pragma once
// One error type and one check macro for the whole project.
// Messages read "<where>: expected <X>, got <Y>[; <fix>]".
#include <sstream>
#include <stdexcept>
#include <string>

namespace pointmaml {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

namespace detail {
inline void append_all(std::ostringstream&) {}
template <typename T, typename... Rest>
void append_all(std::ostringstream& os, const T& first, const Rest&... rest) {
  os << first;
  append_all(os, rest...);
}
}  // namespace detail

/// Concatenates the arguments with operator<< into one string.
template <typename... Args>
std::string cat(const Args&... args) {
  std::ostringstream os;
  detail::append_all(os, args...);
  return os.str();
}

[[noreturn]] inline void fail(const std::string& message) { throw Error(message); }

}  // namespace pointmaml

/// Throws pointmaml::Error with the concatenated message when cond is false.
#define PM_CHECK(cond, ...)                                        \
  do {                                                             \
    if (!(cond)) ::pointmaml::fail(::pointmaml::cat(__VA_ARGS__)); \
  } while (0)
