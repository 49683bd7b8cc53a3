#pragma once
// The formats module (libpointmaml_formats.so, built beside the programs): the code of the formats
// whose libraries are slow to load, HDF5 block files (data/block_store_hdf5.h: libhdf5 maps 38
// libraries, its network drivers' included, 11 ms at every start here) and E57's XML section
// (io/e57_xml.h: libxml2, 2.5 ms). The programs do not link those libraries; the module is loaded
// the first time a block file or an E57 file is read or written, so every other command starts
// without them (README "Benchmarks", start-up).
namespace pointmaml {

/// The address of the module's `symbol`, the module loaded on first use (thread-safe). Looked for in
/// $POINTMAML_MODULE_DIR alone where it is set, else beside the running program, beside the shared
/// object that holds this code (the Python module) and in the build folder; Error naming the
/// places tried and why each failed.
void* formats_module_symbol(const char* symbol);

/// Bumped when an interface of the module changes: a module from another build is refused.
constexpr int kFormatsModuleAbi = 1;

}  // namespace pointmaml
