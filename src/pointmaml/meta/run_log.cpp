#include "pointmaml/meta/run_log.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"

namespace pointmaml {

std::vector<Json> RunLog::read(const std::string& path) {
  std::vector<Json> out;
  if (!std::filesystem::exists(path)) return out;
  std::istringstream in(read_file(path));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      out.push_back(parse_json(line, path));
    } catch (const Error&) {
      // A line torn by a kill mid-write: everything before it is intact.
    }
  }
  return out;
}

RunLog::RunLog(const std::string& dir, int64_t keep_until_step) : path_(dir + "/log.jsonl") {
  ensure_directory(dir);
  std::string kept;
  if (keep_until_step >= 0) {
    for (const Json& e : read(path_)) {
      if (json_value(e, "step", int64_t{0}) <= keep_until_step) kept += e.dump() + "\n";
    }
  }
  write_file_atomic(path_, kept);
  out_.open(path_, std::ios::app);
  PM_CHECK(out_.good(), path_, ": could not open the run log for appending");
}

void RunLog::write(const Json& entry) {
  out_ << entry.dump() << '\n';
  out_.flush();
}

void check_resumable(const std::string& path, const Json& want, const Json& have,
                     const std::vector<std::string>& may_differ) {
  std::string keys;
  int n = 0;
  for (const std::string& k : json_differences(want, have)) {
    if (std::find(may_differ.begin(), may_differ.end(), k) != may_differ.end()) continue;
    if (++n <= 8) keys += (n > 1 ? ", " : "") + k;
  }
  if (n > 8) keys += cat(" and ", n - 8, " more");
  PM_CHECK(n == 0, path, ": expected a checkpoint of this run's config, got one trained with other ", keys,
           "; use a new --out, or --no-resume to start afresh");
}

}  // namespace pointmaml
