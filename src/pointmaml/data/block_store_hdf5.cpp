#include "pointmaml/data/block_store_hdf5.h"

#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <new>

#include "pointmaml/core/check.h"
#include "pointmaml/core/formats_module.h"

namespace pointmaml {
namespace {

// Beyond this a header is corrupt rather than a real block file (64 GiB of features).
constexpr uint64_t kMaxElements = uint64_t{1} << 34;
// Stored bytes to data bytes: deflate's limit is about 1032 to 1.
constexpr uint64_t kMaxExpansion = 1100;

// HDF5 prints its error stack to stderr by default; we turn failures into Errors instead.
void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The innermost HDF5 error description ("truncated file", "can't open object"), for messages.
std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* e, void* data) -> herr_t {
        auto* s = static_cast<std::string*>(data);
        if (n == 0 && e->desc != nullptr) *s = e->desc;
        return 0;
      },
      &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? "unknown HDF5 error" : reason;
}

// Closes an HDF5 handle when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(Handle&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle& operator=(Handle&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void check_h5(herr_t status, const std::string& path, const std::string& what) {
  if (status < 0) fail(cat(path, ": ", what, " failed (", hdf5_reason(), ")"));
}

// ---- writing ---------------------------------------------------------------------------------

void write_dataset(hid_t file, const std::string& path, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                   const void* buf, int gzip_level) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  check_h5(space.ok() ? 0 : -1, path, cat("creating the dataspace of ", name));
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  if (total > 0) {
    // Chunks of whole blocks, about 1 MiB each, each with a Fletcher-32 checksum so that a
    // corrupted file fails to read instead of giving wrong numbers.
    std::vector<hsize_t> chunk = dims;
    hsize_t per_block = 1;
    for (size_t i = 1; i < dims.size(); ++i) per_block *= dims[i];
    const hsize_t bytes = per_block * H5Tget_size(type);
    chunk[0] = std::clamp<hsize_t>((hsize_t{1} << 20) / std::max<hsize_t>(bytes, 1), 1, dims[0]);
    check_h5(H5Pset_chunk(plist.get(), static_cast<int>(chunk.size()), chunk.data()), path, "setting chunks");
    if (gzip_level > 0) {
      check_h5(H5Pset_shuffle(plist.get()), path, "setting the shuffle filter");
      check_h5(H5Pset_deflate(plist.get(), static_cast<unsigned>(gzip_level)), path, "setting gzip");
    }
    check_h5(H5Pset_fletcher32(plist.get()), path, "setting the checksum filter");
  }
  Handle ds(H5Dcreate2(file, name, type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT), H5Dclose);
  check_h5(ds.ok() ? 0 : -1, path, cat("creating dataset ", name));
  if (total > 0) check_h5(H5Dwrite(ds.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf), path, cat("writing ", name));
}

void write_string_attribute(hid_t file, const std::string& path, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  check_h5(H5Tset_size(type.get(), std::max<size_t>(value.size(), 1)), path, "sizing a string type");
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(file, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check_h5(attr.ok() ? 0 : -1, path, cat("creating attribute ", name));
  std::string padded = value;
  padded.resize(std::max<size_t>(value.size(), 1), '\0');
  check_h5(H5Awrite(attr.get(), type.get(), padded.data()), path, cat("writing attribute ", name));
}

template <typename T>
void write_scalar_attribute(hid_t file, const std::string& path, const char* name, hid_t type, T value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(file, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check_h5(attr.ok() ? 0 : -1, path, cat("creating attribute ", name));
  check_h5(H5Awrite(attr.get(), type, &value), path, cat("writing attribute ", name));
}

void write_strings(hid_t file, const std::string& path, const char* name, const std::vector<std::string>& values) {
  size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size());
  std::vector<char> buf(values.size() * width, '\0');
  for (size_t i = 0; i < values.size(); ++i)
    std::copy(values[i].begin(), values[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * width));
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  check_h5(H5Tset_size(type.get(), width), path, "sizing a string type");
  write_dataset(file, path, name, type.get(), {values.size()}, buf.data(), 0);
}

// ---- reading ---------------------------------------------------------------------------------

struct DatasetInfo {
  std::vector<hsize_t> dims;
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t type_size = 0;
  H5T_sign_t sign = H5T_SGN_NONE;
};

bool has_dataset(hid_t file, const char* name) { return H5Lexists(file, name, H5P_DEFAULT) > 0; }

std::string shape_string(const std::vector<hsize_t>& dims) {
  std::string s = "[";
  for (size_t i = 0; i < dims.size(); ++i) s += (i ? "," : "") + std::to_string(dims[i]);
  return s + "]";
}

// HDF5 1.10 trusts a dataset's storage description when reading: chunks larger than a
// fixed-size dataset, or a compact/contiguous size that disagrees with the shape, make H5Dread
// read outside its buffers (a crash, found by fuzz/block_store_fuzz), and external storage would
// read other files. What our writer and h5py write is checked before any read.
// type_size: bytes per value in the file, 0 for variable-length values.
void check_storage(hid_t ds, const std::vector<hsize_t>& dims, const std::vector<hsize_t>& max_dims, size_t type_size,
                   const std::string& path, const char* name) {
  Handle dcpl(H5Dget_create_plist(ds), H5Pclose);
  check_h5(dcpl.ok() ? 0 : -1, path, cat("reading the storage of ", name));
  PM_CHECK(H5Pget_external_count(dcpl.get()) == 0, path, ": dataset ", name,
           " keeps its data in external files; expected it inside the file");
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  if (layout == H5D_CHUNKED) {
    std::vector<hsize_t> chunk(dims.size(), 0);
    const int rank = H5Pget_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
    PM_CHECK(rank == static_cast<int>(dims.size()), path, ": dataset ", name, ": expected chunks of rank ", dims.size(),
             ", got rank ", rank, "; the file is corrupt");
    bool empty = dims.empty();
    for (size_t k = 0; k < dims.size(); ++k) {
      PM_CHECK(chunk[k] >= 1 && (max_dims[k] == H5S_UNLIMITED || chunk[k] <= std::max<hsize_t>(max_dims[k], 1)), path,
               ": dataset ", name, ": expected chunks within its shape ", shape_string(dims), ", got chunks ",
               shape_string(chunk), "; the file is corrupt");
      empty = empty || dims[k] == 0;
    }
    // A chunk missing from the index reads as zeros (the fill value) without an error: an
    // unfinished write, or a corrupted index (the B-tree of files in the old formats, PointNet's
    // own, has no checksum). Every chunk of the grid must be there. (Some corrupted B-tree keys
    // still read as zeros; only files in our format are safe from that.)
    // Unfiltered chunks must hold exactly their bytes: HDF5 copies the chunk's size out of the
    // stored bytes unchecked (a heap overflow when a corrupted file hides its filter pipeline).
    const int nfilters = H5Pget_nfilters(dcpl.get());
    const unsigned all_skipped = nfilters >= 1 && nfilters < 32 ? (1u << nfilters) - 1 : 0;
    hsize_t chunk_bytes = type_size;
    for (hsize_t c : chunk) chunk_bytes *= c;
    std::vector<hsize_t> at(dims.size(), 0);
    hsize_t grid = 1;
    for (size_t k = 0; k < dims.size(); ++k) grid *= (dims[k] + chunk[k] - 1) / chunk[k];
    Handle space(H5Dget_space(ds), H5Sclose);
    hsize_t indexed = 0;
    check_h5(H5Dget_num_chunks(ds, space.get(), &indexed), path, cat("counting the chunks of ", name));
    PM_CHECK(empty || indexed == grid, path, ": dataset ", name, ": expected ", grid, " chunks of ",
             shape_string(chunk), " in its index, got ", indexed, "; the file is incomplete or corrupt");
    while (!empty) {
      unsigned filters = 0;
      haddr_t addr = HADDR_UNDEF;
      hsize_t bytes = 0;
      check_h5(H5Dget_chunk_info_by_coord(ds, at.data(), &filters, &addr, &bytes), path,
               cat("looking up a chunk of ", name));
      PM_CHECK(addr != HADDR_UNDEF && bytes > 0, path, ": dataset ", name, ": the chunk at ", shape_string(at),
               " is missing; the file is incomplete or corrupt");
      const bool raw = nfilters <= 0 || (filters & all_skipped) == all_skipped;
      PM_CHECK(!raw || type_size == 0 || bytes == chunk_bytes, path, ": dataset ", name, ": the unfiltered chunk at ",
               shape_string(at), " stores ", bytes, " bytes, expected ", chunk_bytes, "; the file is corrupt");
      size_t k = dims.size();
      while (k > 0 && (at[k - 1] += chunk[k - 1]) >= dims[k - 1]) at[--k] = 0;  // next chunk, last axis fastest
      if (k == 0) break;
    }
    return;
  }
  PM_CHECK(layout == H5D_CONTIGUOUS || layout == H5D_COMPACT, path, ": dataset ", name,
           ": expected chunked, contiguous or compact storage, got HDF5 layout ", static_cast<int>(layout));
  if (type_size == 0) return;  // variable-length: stored as heap references, not type_size each
  uint64_t bytes = type_size;
  for (hsize_t d : dims) bytes = d == 0 || bytes <= UINT64_MAX / d ? bytes * d : UINT64_MAX;
  const hsize_t stored = H5Dget_storage_size(ds);
  // 0: contiguous space never allocated; HDF5 reads the fill value.
  PM_CHECK(stored == bytes || (stored == 0 && layout == H5D_CONTIGUOUS), path, ": dataset ", name, " stores ", stored,
           " bytes, expected ", bytes, " for shape ", shape_string(dims), " of ", type_size,
           "-byte values; the file is corrupt");
}

DatasetInfo dataset_info(hid_t ds, const std::string& path, const char* name) {
  DatasetInfo info;
  Handle space(H5Dget_space(ds), H5Sclose);
  check_h5(space.ok() ? 0 : -1, path, cat("reading the shape of ", name));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  check_h5(rank, path, cat("reading the rank of ", name));
  info.dims.resize(static_cast<size_t>(rank));
  std::vector<hsize_t> max_dims(static_cast<size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), info.dims.data(), max_dims.data());
  Handle type(H5Dget_type(ds), H5Tclose);
  check_h5(type.ok() ? 0 : -1, path, cat("reading the type of ", name));
  info.type_class = H5Tget_class(type.get());
  info.type_size = H5Tget_size(type.get());
  if (info.type_class == H5T_INTEGER) info.sign = H5Tget_sign(type.get());
  const bool variable = H5Tis_variable_str(type.get()) > 0 || info.type_class == H5T_VLEN;
  check_storage(ds, info.dims, max_dims, variable ? 0 : info.type_size, path, name);
  return info;
}

std::string class_name(const DatasetInfo& info) {
  switch (info.type_class) {
    case H5T_INTEGER:
      return cat(info.sign == H5T_SGN_NONE ? "uint" : "int", 8 * info.type_size);
    case H5T_FLOAT:
      return cat("float", 8 * info.type_size);
    case H5T_STRING:
      return "string";
    default:
      return "a compound or other non-numeric type";
  }
}

// Reads a whole dataset converted to `mem_type` into `out` (resized to `count` elements).
template <typename T>
void read_all(hid_t ds, hid_t mem_type, uint64_t count, std::vector<T>& out, const std::string& path,
              const char* name) {
  PM_CHECK(count <= kMaxElements, path, ": dataset ", name, " claims ", count, " elements; expected a block file");
  // A header can claim any shape, but the data must be in the file: refuse before allocating
  // (gzip expands at most ~1032 times; our features are stored uncompressed).
  Handle type(H5Dget_type(ds), H5Tclose);
  const uint64_t bytes = count * std::max<size_t>(H5Tget_size(type.get()), 1);
  const uint64_t stored = H5Dget_storage_size(ds);
  PM_CHECK(bytes <= kMaxExpansion * stored, path, ": dataset ", name, " claims ", count, " elements (", bytes,
           " bytes) but the file stores ", stored, " bytes of it; truncated or corrupt?");
  try {
    out.resize(static_cast<size_t>(count));
  } catch (const std::bad_alloc&) {
    fail(cat(path, ": not enough memory for dataset ", name, " (", count, " elements)"));
  }
  if (count > 0)
    check_h5(H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), path, cat("reading ", name));
}

std::vector<std::string> read_strings(hid_t ds, const std::string& path, const char* name, hsize_t count) {
  Handle type(H5Dget_type(ds), H5Tclose);
  PM_CHECK(H5Tget_class(type.get()) == H5T_STRING, path, ": expected ", name, " to hold strings");
  std::vector<std::string> out(static_cast<size_t>(count));
  if (count == 0) return out;
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    std::vector<char*> ptrs(static_cast<size_t>(count), nullptr);
    check_h5(H5Dread(ds, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), path, cat("reading ", name));
    for (size_t i = 0; i < ptrs.size(); ++i) out[i] = ptrs[i] ? ptrs[i] : "";
    Handle space(H5Dget_space(ds), H5Sclose);
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mem.get(), space.get(), H5P_DEFAULT, ptrs.data());
#else
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, ptrs.data());
#endif
  } else {
    const size_t width = H5Tget_size(type.get());
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), width);
    std::vector<char> buf(static_cast<size_t>(count) * width);
    check_h5(H5Dread(ds, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), path, cat("reading ", name));
    for (size_t i = 0; i < out.size(); ++i) {
      const char* s = buf.data() + i * width;
      out[i].assign(s, std::find(s, s + width, '\0'));
    }
  }
  return out;
}

bool has_attribute(hid_t file, const char* name) { return H5Aexists(file, name) > 0; }

std::string read_string_attribute(hid_t file, const std::string& path, const char* name) {
  Handle attr(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
  check_h5(attr.ok() ? 0 : -1, path, cat("opening attribute ", name));
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  PM_CHECK(H5Tget_class(type.get()) == H5T_STRING, path, ": expected attribute ", name, " to be a string");
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  PM_CHECK(H5Sget_simple_extent_npoints(space.get()) == 1, path, ": expected attribute ", name, " to be one string");
  if (H5Tis_variable_str(type.get()) > 0) {
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    char* p = nullptr;
    check_h5(H5Aread(attr.get(), mem.get(), &p), path, cat("reading attribute ", name));
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  const size_t width = H5Tget_size(type.get());
  std::vector<char> buf(width + 1, '\0');
  check_h5(H5Aread(attr.get(), type.get(), buf.data()), path, cat("reading attribute ", name));
  return std::string(buf.data());
}

template <typename T>
T read_scalar_attribute(hid_t file, const std::string& path, const char* name, hid_t mem_type) {
  Handle attr(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
  check_h5(attr.ok() ? 0 : -1, path, cat("opening attribute ", name));
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  PM_CHECK(H5Sget_simple_extent_npoints(space.get()) == 1, path, ": expected attribute ", name, " to be one number");
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  const H5T_class_t c = H5Tget_class(type.get());
  PM_CHECK(c == H5T_INTEGER || c == H5T_FLOAT, path, ": expected attribute ", name, " to be a number");
  T value{};
  check_h5(H5Aread(attr.get(), mem_type, &value), path, cat("reading attribute ", name));
  return value;
}

Handle open_dataset(hid_t file, const std::string& path, const char* name, const std::string& expected) {
  PM_CHECK(has_dataset(file, name), path, ": expected a dataset '", name, "' (", expected, "), found none",
           "; is this a block file (pointmaml blocks or PointNet's ply_data_all_*.h5)?");
  Handle ds(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  check_h5(ds.ok() ? 0 : -1, path, cat("opening dataset ", name));
  return ds;
}

// ---- load_blocks' steps ----------------------------------------------------------------------

Handle open_block_file(const std::string& path) {
  std::error_code ec;
  PM_CHECK(std::filesystem::is_regular_file(path, ec), path, ": expected a block file (.h5), got ",
           std::filesystem::exists(path, ec) ? "something that is not a regular file" : "no such file");
  PM_CHECK(H5Fis_hdf5(path.c_str()) > 0, path, ": expected an HDF5 file, got something else (",
           std::filesystem::file_size(path, ec), " bytes without an HDF5 signature)");
  H5Eclear2(H5E_DEFAULT);
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) fail(cat(path, ": could not open as HDF5 (", hdf5_reason(), "); truncated or corrupt?"));
  return file;
}

void read_header(hid_t f, const std::string& path, BlockSet& out) {
  if (has_attribute(f, "version")) {
    const int version = read_scalar_attribute<int32_t>(f, path, "version", H5T_NATIVE_INT32);
    PM_CHECK(version >= 1 && version <= kBlockStoreVersion, path, ": expected block file version 1..",
             kBlockStoreVersion, ", got ", version, "; written by a newer pointmaml?");
  }
  if (has_attribute(f, "features")) out.features = parse_feature_mode(read_string_attribute(f, path, "features"));
  if (has_attribute(f, "block_size"))
    out.block_size = read_scalar_attribute<double>(f, path, "block_size", H5T_NATIVE_DOUBLE);
  if (has_attribute(f, "stride")) out.stride = read_scalar_attribute<double>(f, path, "stride", H5T_NATIVE_DOUBLE);
  if (has_attribute(f, "voxel")) out.voxel = read_scalar_attribute<double>(f, path, "voxel", H5T_NATIVE_DOUBLE);
  if (has_attribute(f, "padding")) out.padding = parse_padding(read_string_attribute(f, path, "padding"));
}

// 'data' [B,P,9]; returns its shape, which the other datasets must match.
std::vector<hsize_t> read_features(hid_t f, const std::string& path, BlockSet& out) {
  Handle data = open_dataset(f, path, "data", "float32 [B,P,9]");
  const DatasetInfo di = dataset_info(data.get(), path, "data");
  PM_CHECK(di.dims.size() == 3 && di.dims[2] == kFeatureDim, path, ": expected dataset 'data' of shape [B,P,9], got ",
           shape_string(di.dims));
  PM_CHECK(di.type_class == H5T_FLOAT, path, ": expected dataset 'data' of floats, got ", class_name(di));
  const hsize_t n = di.dims[0], p = di.dims[1];
  PM_CHECK(p >= 1 || n == 0, path, ": expected at least one point per block, got shape ", shape_string(di.dims));
  PM_CHECK(p <= static_cast<hsize_t>(INT32_MAX), path, ": expected fewer points per block, got ", p);
  out.points = static_cast<int>(p);
  read_all(data.get(), H5T_NATIVE_FLOAT, n * p * kFeatureDim, out.data, path, "data");
  return di.dims;
}

void read_labels(hid_t f, const std::string& path, const std::vector<hsize_t>& data_dims, BlockSet& out) {
  const hsize_t n = data_dims[0], p = data_dims[1];
  Handle label = open_dataset(f, path, "label", "uint8 [B,P]");
  const DatasetInfo li = dataset_info(label.get(), path, "label");
  PM_CHECK(li.dims.size() == 2 && li.dims[0] == n && li.dims[1] == p, path, ": expected dataset 'label' of shape [", n,
           ",", p, "] to match 'data' ", shape_string(data_dims), ", got ", shape_string(li.dims));
  PM_CHECK(li.type_class == H5T_INTEGER, path, ": expected dataset 'label' of integers, got ", class_name(li));
  if (li.type_size == 1 && li.sign == H5T_SGN_NONE) {
    read_all(label.get(), H5T_NATIVE_UINT8, n * p, out.label, path, "label");
    return;
  }
  std::vector<int64_t> wide;
  read_all(label.get(), H5T_NATIVE_INT64, n * p, wide, path, "label");
  out.label.resize(wide.size());
  for (size_t i = 0; i < wide.size(); ++i) {
    PM_CHECK(wide[i] >= 0 && wide[i] <= 255, path, ": label of block ", i / p, " point ", i % p,
             ": expected a class index 0..255, got ", wide[i]);
    out.label[i] = static_cast<uint8_t>(wide[i]);
  }
}

// An optional dataset, opened and described; `ok()` false when the file has none.
Handle open_optional(hid_t f, const std::string& path, const char* name, DatasetInfo& info) {
  if (!has_dataset(f, name)) return Handle(-1, H5Dclose);
  Handle ds(H5Dopen2(f, name, H5P_DEFAULT), H5Dclose);
  check_h5(ds.ok() ? 0 : -1, path, cat("opening dataset ", name));
  info = dataset_info(ds.get(), path, name);
  return ds;
}

// 'room_names' [R] and 'room' [B] (-1 for every block when absent).
void read_rooms(hid_t f, const std::string& path, hsize_t n, BlockSet& out) {
  DatasetInfo ri;
  if (Handle ds = open_optional(f, path, "room_names", ri); ds.ok()) {
    PM_CHECK(ri.dims.size() == 1, path, ": expected dataset 'room_names' of shape [R], got ", shape_string(ri.dims));
    out.room_names = read_strings(ds.get(), path, "room_names", ri.dims[0]);
  }
  Handle ds = open_optional(f, path, "room", ri);
  if (!ds.ok()) {
    out.room.assign(static_cast<size_t>(n), -1);
    return;
  }
  PM_CHECK(ri.dims.size() == 1 && ri.dims[0] == n && ri.type_class == H5T_INTEGER, path,
           ": expected dataset 'room' of integers of shape [", n, "], got ", class_name(ri), " ",
           shape_string(ri.dims));
  read_all(ds.get(), H5T_NATIVE_INT32, n, out.room, path, "room");
  for (size_t i = 0; i < out.room.size(); ++i) {
    PM_CHECK(out.room[i] >= -1 && out.room[i] < static_cast<int32_t>(out.room_names.size()), path, ": room of block ",
             i, ": expected -1 or an index into the ", out.room_names.size(), " room_names, got ", out.room[i]);
  }
}

// 'point_index' [B,P] (optional) and 'with_replacement' [B] (0 for every block when absent).
void read_sampling(hid_t f, const std::string& path, hsize_t n, hsize_t p, BlockSet& out) {
  DatasetInfo pi;
  if (Handle ds = open_optional(f, path, "point_index", pi); ds.ok()) {
    PM_CHECK(pi.dims.size() == 2 && pi.dims[0] == n && pi.dims[1] == p && pi.type_class == H5T_INTEGER, path,
             ": expected dataset 'point_index' of integers of shape [", n, ",", p, "], got ", class_name(pi), " ",
             shape_string(pi.dims));
    read_all(ds.get(), H5T_NATIVE_INT64, n * p, out.point_index, path, "point_index");
  }
  DatasetInfo wi;
  Handle ds = open_optional(f, path, "with_replacement", wi);
  if (!ds.ok()) {
    out.with_replacement.assign(static_cast<size_t>(n), 0);
    return;
  }
  PM_CHECK(wi.dims.size() == 1 && wi.dims[0] == n && wi.type_class == H5T_INTEGER, path,
           ": expected dataset 'with_replacement' of integers of shape [", n, "], got ", class_name(wi), " ",
           shape_string(wi.dims));
  read_all(ds.get(), H5T_NATIVE_UINT8, n, out.with_replacement, path, "with_replacement");
}

// save_blocks' file, written at `tmp`.
void write_blocks(const std::string& tmp, const std::string& path, const BlockSet& blocks,
                  const BlockStoreOptions& options) {
  silence_hdf5();
  const hsize_t n = static_cast<hsize_t>(blocks.size());
  const hsize_t p = static_cast<hsize_t>(blocks.points);
  // HDF5 1.10's format checksums all metadata, chunk indexes included, so that HDF5 refuses
  // a corrupted header instead of parsing it (1.10.8 crashes on some, found by
  // fuzz/block_store_fuzz) and a corrupted index is not read as zeros (1.8's chunk B-tree has
  // no checksum). Readable by HDF5 >= 1.10, h5py included.
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  check_h5(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_LATEST), path, "choosing the file format");
  Handle file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose);
  check_h5(file.ok() ? 0 : -1, path, "creating the file (is the folder writable?)");
  const hid_t f = file.get();
  const int level = options.gzip_level;
  // Float features barely shrink under gzip (~25%) but would take 5× the write time.
  write_dataset(f, path, "data", H5T_NATIVE_FLOAT, {n, p, kFeatureDim}, blocks.data.data(), 0);
  write_dataset(f, path, "label", H5T_NATIVE_UINT8, {n, p}, blocks.label.data(), level);
  std::vector<int32_t> room = blocks.room;
  if (room.empty()) room.assign(static_cast<size_t>(n), -1);
  write_dataset(f, path, "room", H5T_NATIVE_INT32, {n}, room.data(), level);
  write_strings(f, path, "room_names", blocks.room_names);
  if (!blocks.point_index.empty()) {
    write_dataset(f, path, "point_index", H5T_NATIVE_INT64, {n, p}, blocks.point_index.data(), level);
  }
  std::vector<uint8_t> repl = blocks.with_replacement;
  if (repl.empty()) repl.assign(static_cast<size_t>(n), 0);
  write_dataset(f, path, "with_replacement", H5T_NATIVE_UINT8, {n}, repl.data(), level);
  write_string_attribute(f, path, "format", "pointmaml-blocks");
  write_scalar_attribute<int32_t>(f, path, "version", H5T_NATIVE_INT32, kBlockStoreVersion);
  write_string_attribute(f, path, "features", feature_mode_name(blocks.features));
  write_scalar_attribute<double>(f, path, "block_size", H5T_NATIVE_DOUBLE, blocks.block_size);
  write_scalar_attribute<double>(f, path, "stride", H5T_NATIVE_DOUBLE, blocks.stride);
  write_scalar_attribute<double>(f, path, "voxel", H5T_NATIVE_DOUBLE, blocks.voxel);
  write_string_attribute(f, path, "padding", padding_name(blocks.padding));
  check_h5(H5Fflush(f, H5F_SCOPE_LOCAL), path, "flushing");
}

void read_blocks(const std::string& path, BlockSet& out) {
  silence_hdf5();
  const Handle file = open_block_file(path);
  const hid_t f = file.get();
  read_header(f, path, out);
  const std::vector<hsize_t> dims = read_features(f, path, out);
  read_labels(f, path, dims, out);
  read_rooms(f, path, dims[0], out);
  read_sampling(f, path, dims[0], dims[1], out);
}

}  // namespace
}  // namespace pointmaml

extern "C" __attribute__((visibility("default"))) const pointmaml::BlockStoreHdf5* pointmaml_block_store_hdf5() {
  using namespace pointmaml;
  static const BlockStoreHdf5 table{
      kFormatsModuleAbi, BlockStoreHdf5::kLayout,
      [](const std::string& tmp, const std::string& path, const BlockSet& blocks, const BlockStoreOptions& options) {
        return message_of([&] { write_blocks(tmp, path, blocks, options); });
      },
      [](const std::string& path, BlockSet& out) { return message_of([&] { read_blocks(path, out); }); }};
  return &table;
}
