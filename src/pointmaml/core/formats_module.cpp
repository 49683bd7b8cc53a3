#include "pointmaml/core/formats_module.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "pointmaml/core/check.h"

namespace pointmaml {
namespace {

namespace fs = std::filesystem;

constexpr const char* kModuleFile = "libpointmaml_formats.so";

std::vector<fs::path> module_folders() {
  std::vector<fs::path> folders;
  if (const char* dir = std::getenv("POINTMAML_MODULE_DIR"); dir != nullptr && *dir != '\0') return {fs::path(dir)};
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) folders.push_back(self.parent_path());
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&formats_module_symbol), &info) != 0 && info.dli_fname != nullptr &&
      *info.dli_fname != '\0')
    folders.push_back(fs::path(info.dli_fname).parent_path());
#ifdef POINTMAML_MODULE_BUILD_DIR
  folders.emplace_back(POINTMAML_MODULE_BUILD_DIR);
#endif
  return folders;
}

void* open_module() {
  std::string tried;
  std::vector<fs::path> seen;
  for (const fs::path& dir : module_folders()) {
    const fs::path file = dir / kModuleFile;
    std::error_code ec;
    if (std::find(seen.begin(), seen.end(), file) != seen.end()) continue;
    seen.push_back(file);
    if (!fs::exists(file, ec)) {
      tried += cat("\n  ", file.string(), ": no such file");
      continue;
    }
    if (void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL)) return handle;
    const char* why = dlerror();
    tried += cat("\n  ", file.string(), ": ", why ? why : "dlopen failed");
  }
  fail(cat("pointmaml: could not load its formats module ", kModuleFile,
           " (HDF5 block files are read and written there, E57 files read); looked in:", tried,
           "\nexpected it beside the program (it is built with it), or set POINTMAML_MODULE_DIR to its folder"));
}

}  // namespace

void* formats_module_symbol(const char* symbol) {
  static std::once_flag once;
  static void* handle = nullptr;
  static std::string error;
  std::call_once(once, [] {
    try {
      handle = open_module();
    } catch (const Error& e) {
      error = e.what();
    }
  });
  if (handle == nullptr) fail(error);
  void* address = dlsym(handle, symbol);
  PM_CHECK(address != nullptr, "pointmaml: its formats module ", kModuleFile, " has no ", symbol,
           "; expected the module built with this program (a stale build folder?)");
  return address;
}

}  // namespace pointmaml
