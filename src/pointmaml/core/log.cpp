#include "pointmaml/core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace pointmaml::log {
namespace {
std::atomic<int> g_level{static_cast<int>(Level::kInfo)};
std::atomic<long> g_warnings{0};
std::mutex g_mutex;
}  // namespace

void set_level(Level l) { g_level = static_cast<int>(l); }
Level level() { return static_cast<Level>(g_level.load()); }
long warning_count() { return g_warnings.load(); }
void reset_warning_count() { g_warnings = 0; }

void write(Level l, const std::string& message) {
  if (l == Level::kWarn) ++g_warnings;
  if (static_cast<int>(l) < g_level.load()) return;
  const char* tag = l == Level::kWarn ? "warning: " : l == Level::kError ? "error: " : "";
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "%s%s\n", tag, message.c_str());
}

}  // namespace pointmaml::log
