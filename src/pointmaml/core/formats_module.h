#pragma once
// The formats module (libpointmaml_formats.so, built beside the programs): the code of the formats
// whose libraries are slow to load, HDF5 block files (data/block_store_hdf5.h: libhdf5 maps 38
// libraries, its network drivers' included, 11 ms at every start here) and E57's XML section
// (io/e57_xml.h: libxml2, 2.5 ms). The programs do not link those libraries; the module is loaded
// the first time a block file or an E57 file is read or written, so every other command starts
// without them (README "Benchmarks", start-up).
#include <exception>
#include <string>

#include "pointmaml/core/check.h"

namespace pointmaml {

/// The address of the module's `symbol`, the module loaded on first use (thread-safe). Looked for in
/// $POINTMAML_MODULE_DIR alone where it is set, else beside the running program, beside the shared
/// object that holds this code (the Python module) and in the build folder; Error naming the
/// places tried and why each failed.
void* formats_module_symbol(const char* symbol);

/// Bumped when an interface of the module changes: a module from another build is refused.
constexpr int kFormatsModuleAbi = 1;

/// The module's table of functions that `entry` (an extern "C" function returning a pointer to
/// it) gives, loaded once; Error when its `abi` is not kFormatsModuleAbi or its `layout` (the sizes
/// of the types its functions take, Table::kLayout in the module's build) is not this build's.
template <typename Table>
const Table& formats_module_table(const char* entry) {
  static const Table* table = [entry] {
    using Entry = const Table* (*)();
    const Table* t = reinterpret_cast<Entry>(formats_module_symbol(entry))();
    PM_CHECK(t->abi == kFormatsModuleAbi && t->layout == Table::kLayout, "pointmaml: its formats module has interface ",
             t->abi, " (layout ", t->layout, "), expected ", kFormatsModuleAbi, " (layout ", Table::kLayout,
             "): a module from another build beside the program? Rebuild both");
    return t;
  }();
  return *table;
}

/// Inside the module: what `f` throws, as a message ("": nothing), so that no exception crosses
/// the module's boundary.
template <typename F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what()[0] != '\0' ? e.what() : "unknown error";
  } catch (...) {
    return "unknown error";
  }
  return {};
}

}  // namespace pointmaml

/// The table of the module's extern "C" function `entry` (declared by the table's header): loaded
/// with the module, or, where the build links the module's code into the program
/// (POINTMAML_FORMATS_BUILT_IN: fuzz builds), called directly.
#ifdef POINTMAML_FORMATS_BUILT_IN
#define PM_FORMATS_TABLE(Table, entry) (*entry())
#else
#define PM_FORMATS_TABLE(Table, entry) (::pointmaml::formats_module_table<Table>(#entry))
#endif
