#include "io/hdf5_file.hpp"

#include "io/global_heap_check.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>

namespace bipedmc {

namespace {

// ---------------------------------------------------------------------------------------
// Errors

// ---------------------------------------------------------------------------------------
// The library's shutdown
//
// HDF5 1.10 registers H5_term_library with atexit when it initialises, and that closes every
// file still open.  A file whose H5Fclose failed (a full disk: the last metadata cannot be
// flushed) stays registered half torn down, and H5_term_library then dereferences it: a
// segfault at exit, after the error was reported (issue #11).  So the library is told not to
// register itself (H5dont_atexit, before its first call) and our own exit handler shuts it
// down instead, unless a close has failed: then the process leaves the library as it is (the
// operating system closes the descriptors; there is nothing left to flush that could succeed).

std::atomic<bool> g_close_failed{false};

extern "C" void close_library_at_exit() {
  if (!g_close_failed.load()) H5close();
}

/// Called before the first HDF5 call of the process (every file is created or opened here).
void initialise_library() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (H5dont_atexit() >= 0) std::atexit(close_library_at_exit);
  });
}

/// Switches off HDF5's printing of its error stack to stderr; failures are reported
/// through exceptions instead.  (Serial HDF5: one global setting.)
void silence_hdf5_errors() {
  initialise_library();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

/// One line out of an HDF5 error description.  A failed write's description spans lines
/// ("file write failed: time = ...\n, filename = ..., errno = 28, error message = 'No space
/// left on device', buf = ..."): it becomes "file write failed: No space left on device".
std::string one_line(std::string text) {
  const std::string key = "error message = '";
  const std::size_t at = text.find(key);
  if (at != std::string::npos) {
    const std::size_t first = at + key.size();
    const std::size_t last = text.find('\'', first);
    const std::size_t colon = text.find(':');
    const std::string reason =
        text.substr(first, last == std::string::npos ? std::string::npos : last - first);
    text = (colon != std::string::npos && colon < at ? text.substr(0, colon) + ": " : std::string()) + reason;
  }
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '\r', ' ');
  return text;
}

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* client) {
  if (n != 0 || err == nullptr) return 0;
  auto* out = static_cast<std::string*>(client);
  char minor[256] = "";
  if (H5Eget_msg(err->min_num, nullptr, minor, sizeof minor) < 0) minor[0] = '\0';
  *out = one_line(err->desc != nullptr ? err->desc : "");
  if (minor[0] != '\0') *out = out->empty() ? std::string(minor) : *out + " (" + minor + ")";
  return 0;
}

/// The innermost entry of the current HDF5 error stack, then clears the stack.
/// Must be called right after the failing call (every API call resets the stack).
std::string error_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

herr_t find_checksum_error(unsigned, const H5E_error2_t* err, void* client) {
  if (err == nullptr || err->desc == nullptr) return 0;
  const std::string desc = err->desc;
  if (desc.find("checksum") != std::string::npos || desc.find("truncated file") != std::string::npos)
    *static_cast<bool*>(client) = true;
  return 0;
}

[[noreturn]] void fail(const std::string& action, const std::string& where) {
  // A failed checksum (Fletcher-32 of a chunk, or of metadata) anywhere on the stack: the file
  // is damaged, an input error (exit 2), not an I/O failure.
  bool damaged = false;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, find_checksum_error, &damaged);
  const std::string detail = error_detail();
  const std::string what =
      "HDF5: cannot " + action + " '" + where + "'" + (detail.empty() ? "" : ": " + detail);
  if (damaged) throw H5DamageError(what + " (the file is damaged)");
  throw std::runtime_error(what);
}

hid_t check_id(hid_t id, const std::string& action, const std::string& where) {
  if (id < 0) fail(action, where);
  return id;
}

void check(herr_t status, const std::string& action, const std::string& where) {
  if (status < 0) fail(action, where);
}

H5Id owned(hid_t id, H5Id::Closer closer, const std::string& action, const std::string& where) {
  return H5Id(check_id(id, action, where), closer);
}

// ---------------------------------------------------------------------------------------
// Format

std::atomic<H5Format> g_created_format{H5Format::kChecksummed};

/// Superblock version of the file holding `loc` (0 for the earliest format, 3 for v110).
unsigned superblock_version(hid_t loc, const std::string& where) {
  const H5Id file = owned(H5Iget_file_id(loc), H5Fclose, "find the file of", where);
  H5F_info2_t info;
  check(H5Fget_info2(file.get(), &info), "read the format of", where);
  return info.super.version;
}

/// True when objects created in the file of `loc` get checksums: a file of the 1.10 format.
bool checksummed_file(hid_t loc, const std::string& where) {
  return superblock_version(loc, where) >= 3;
}

void set_fletcher32(hid_t dcpl, const std::string& where) {
  check(H5Pset_fletcher32(dcpl), "set the checksum of", where);
}

// ---------------------------------------------------------------------------------------
// Types

template <class T> struct Traits;
template <> struct Traits<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static constexpr H5T_class_t kClass = H5T_FLOAT;
};
template <> struct Traits<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static constexpr H5T_class_t kClass = H5T_INTEGER;
};

/// Variable-length string type (also usable as the memory type: char* per element).
H5Id vlen_string_type(H5T_cset_t cset, const std::string& where) {
  const std::string action = "make a string type for";
  H5Id type = owned(H5Tcopy(H5T_C_S1), H5Tclose, action, where);
  check(H5Tset_size(type.get(), H5T_VARIABLE), action, where);
  check(H5Tset_cset(type.get(), cset), action, where);
  return type;
}

H5Id simple_space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>* maxdims,
                  const std::string& where) {
  if (dims.empty()) return owned(H5Screate(H5S_SCALAR), H5Sclose, "make a dataspace for", where);
  return owned(
      H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims ? maxdims->data() : nullptr),
      H5Sclose, "make a dataspace for", where);
}

std::vector<hsize_t> space_dims(hid_t space, const std::string& where) {
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail("read the shape of", where);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), "read the shape of", where);
  return dims;
}

hsize_t product(const std::vector<hsize_t>& dims) {
  hsize_t n = 1;
  for (hsize_t d : dims)
    n *= d;
  return n;
}

/// Link creation property list that creates missing intermediate groups ("a/b/c").
H5Id link_plist(const std::string& where) {
  H5Id lcpl = owned(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "make a property list for", where);
  check(H5Pset_create_intermediate_group(lcpl.get(), 1), "make a property list for", where);
  return lcpl;
}

/// Links and attributes of a checksummed file are kept in their object's header (compact
/// storage), never in a fractal heap: HDF5 checksums the headers but not the heaps' blocks, and
/// reading a damaged heap block can crash the library instead of failing (issue #31).
constexpr unsigned kMaxCompact = 65535;

void set_compact_storage(hid_t plist, bool links, const std::string& where) {
  check(H5Pset_attr_phase_change(plist, kMaxCompact, 0), "make a property list for", where);
  if (links) check(H5Pset_link_phase_change(plist, kMaxCompact, 0), "make a property list for", where);
}

/// Object creation property list (group or dataset) without modification times; links and
/// attributes compact in a checksummed file.
H5Id object_plist(hid_t cls, const std::string& where, bool checksummed = false) {
  H5Id plist = owned(H5Pcreate(cls), H5Pclose, "make a property list for", where);
  check(H5Pset_obj_track_times(plist.get(), 0), "make a property list for", where);
  if (checksummed) set_compact_storage(plist.get(), cls == H5P_GROUP_CREATE, where);
  return plist;
}

/// Chunked layout, with shuffle + deflate when level > 0 and deflate is available, then
/// Fletcher-32 (of the stored bytes) when `checksum`.
void set_chunking(hid_t dcpl, const std::vector<hsize_t>& chunk, int deflate_level, bool checksum,
                  const std::string& where) {
  if (deflate_level < 0 || deflate_level > 9)
    throw std::invalid_argument("deflate level " + std::to_string(deflate_level) + " outside 0..9 for '" +
                                where + "'");
  check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "set the chunks of", where);
  if (deflate_level > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
    check(H5Pset_shuffle(dcpl), "set the filters of", where);
    check(H5Pset_deflate(dcpl, static_cast<unsigned>(deflate_level)), "set the filters of", where);
  }
  H5Eclear2(H5E_DEFAULT);
  if (checksum) set_fletcher32(dcpl, where);
}

// ---------------------------------------------------------------------------------------
// Attributes

std::string attribute_where(const std::string& where, const std::string& name) {
  return where + "@" + name;
}

/// Creates (replacing an existing one) and writes an attribute of n elements of
/// mem_type from buf (rank 0 when scalar).
void write_attribute(hid_t obj, const std::string& where, const std::string& name, hid_t file_type,
                     hid_t mem_type, const std::vector<hsize_t>& dims, const void* buf) {
  const std::string aw = attribute_where(where, name);
  const htri_t exists = H5Aexists(obj, name.c_str());
  if (exists < 0) fail("look up attribute", aw);
  if (exists > 0) check(H5Adelete(obj, name.c_str()), "replace attribute", aw);
  H5Id space = simple_space(dims, nullptr, aw);
  H5Id attr = owned(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                    "create attribute", aw);
  if (product(dims) > 0) check(H5Awrite(attr.get(), mem_type, buf), "write attribute", aw);
  check(attr.close(), "close attribute", aw);
}

template <class T>
void write_numeric_attribute(hid_t obj, const std::string& where, const std::string& name, const T* data,
                             const std::vector<hsize_t>& dims) {
  write_attribute(obj, where, name, Traits<T>::file(), Traits<T>::mem(), dims, data);
}

/// The longest string attribute (all its strings, in bytes) written fixed-length.  Fixed-length
/// strings live in their object's header (checksummed in a file of the 1.10 format; an object
/// header message holds at most 64 kB); a longer one is written variable-length, its text in the
/// global heap (no checksum; walked by global_heap_damage before it is read).
constexpr std::size_t kMaxFixedStringBytes = 48 * 1024;

/// The one writer of string attributes (scalar or 1-D): fixed-length UTF-8, null padded, as wide
/// as the longest string (at least 1 byte), so that the text is covered by the object header's
/// checksum (issue #31: the global heap that holds variable-length text has none).
void write_string_attribute_impl(hid_t obj, const std::string& where, const std::string& name,
                                 const std::vector<std::string>& values, bool scalar) {
  const std::string aw = attribute_where(where, name);
  const std::vector<hsize_t> dims = scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()};
  std::size_t width = 1;
  for (const std::string& v : values)
    width = std::max(width, v.size());
  if (width * std::max<std::size_t>(values.size(), 1) > kMaxFixedStringBytes) {
    H5Id type = vlen_string_type(H5T_CSET_UTF8, aw);
    std::vector<const char*> ptrs;
    ptrs.reserve(values.size());
    for (const std::string& v : values)
      ptrs.push_back(v.c_str());
    write_attribute(obj, where, name, type.get(), type.get(), dims, ptrs.data());
    return;
  }
  const std::string action = "make a string type for";
  H5Id type = owned(H5Tcopy(H5T_C_S1), H5Tclose, action, aw);
  check(H5Tset_size(type.get(), width), action, aw);
  check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), action, aw);
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), action, aw);
  std::vector<char> buf(width * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::copy(values[i].begin(), values[i].end(), buf.begin() + static_cast<std::ptrdiff_t>(i * width));
  write_attribute(obj, where, name, type.get(), type.get(), dims, buf.data());
}

/// Throws H5DamageError when the global heap of the file `path` (the text of variable-length
/// strings) is damaged: HDF5 can crash reading a variable-length string from it.  The file is
/// walked once per version of it (device, inode, size, modification time), so that a file
/// written before issue #31, whose every string attribute is variable-length, is walked once.
void check_global_heap(const std::string& path, const std::string& where) {
  static std::mutex mutex;
  static std::map<std::string, std::string> checked; // identity -> first finding ("" = sound)
  struct stat st {};
  std::string identity = path;
  if (::stat(path.c_str(), &st) == 0)
    identity += "|" + std::to_string(st.st_dev) + "|" + std::to_string(st.st_ino) + "|" +
                std::to_string(st.st_size) + "|" + std::to_string(st.st_mtim.tv_sec) + "." +
                std::to_string(st.st_mtim.tv_nsec);
  std::string finding;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    const auto it = checked.find(identity);
    if (it != checked.end()) {
      finding = it->second;
    } else {
      const std::vector<std::string> found = global_heap_damage(path);
      finding = found.empty() ? std::string() : found.front();
      checked.emplace(identity, finding);
    }
  }
  if (!finding.empty())
    throw H5DamageError("HDF5: cannot read attribute '" + where + "': " + finding + " (the file is damaged)");
}

struct OpenAttribute {
  H5Id attr, type, space;
  hsize_t n = 0;
  std::string file; ///< path of the file holding the attribute
  std::string where;
};

OpenAttribute open_attribute(hid_t obj, const std::string& where, const std::string& name) {
  OpenAttribute a;
  a.where = attribute_where(where, name);
  a.attr = owned(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, "open attribute", a.where);
  a.type = owned(H5Aget_type(a.attr.get()), H5Tclose, "read the type of attribute", a.where);
  a.space = owned(H5Aget_space(a.attr.get()), H5Sclose, "read the shape of attribute", a.where);
  const hssize_t n = H5Sget_simple_extent_npoints(a.space.get());
  if (n < 0) fail("read the shape of attribute", a.where);
  a.n = static_cast<hsize_t>(n);
  const ssize_t length = H5Fget_name(obj, nullptr, 0);
  if (length > 0) {
    std::vector<char> name_buf(static_cast<std::size_t>(length) + 1, '\0');
    if (H5Fget_name(obj, name_buf.data(), name_buf.size()) > 0) a.file = name_buf.data();
  }
  H5Eclear2(H5E_DEFAULT);
  return a;
}

std::vector<std::string> read_strings_impl(hid_t obj, const std::string& where, const std::string& name) {
  OpenAttribute a = open_attribute(obj, where, name);
  if (H5Tget_class(a.type.get()) != H5T_STRING)
    throw std::runtime_error("HDF5: attribute '" + a.where + "' is not a string");
  std::vector<std::string> out;
  out.reserve(a.n);
  if (a.n == 0) return out;
  const htri_t is_vlen = H5Tis_variable_str(a.type.get());
  if (is_vlen < 0) fail("read the type of attribute", a.where);
  if (is_vlen > 0) {
    // The text is in the global heap (a file written before issue #31, or a text over
    // kMaxFixedStringBytes): walk it before HDF5 reads from it.
    check_global_heap(a.file, a.where);
    H5Id mem = vlen_string_type(H5Tget_cset(a.type.get()), a.where);
    std::vector<char*> buf(a.n, nullptr);
    check(H5Aread(a.attr.get(), mem.get(), buf.data()), "read attribute", a.where);
    for (const char* s : buf)
      out.emplace_back(s != nullptr ? s : "");
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mem.get(), a.space.get(), H5P_DEFAULT, buf.data());
#else
    H5Dvlen_reclaim(mem.get(), a.space.get(), H5P_DEFAULT, buf.data());
#endif
    return out;
  }
  // Fixed-length strings: read as NUL-terminated strings one byte longer.
  const std::size_t size = H5Tget_size(a.type.get()) + 1;
  if (size < 2 || a.n > (std::size_t{64} << 20) / size)
    throw H5DamageError("HDF5: attribute '" + a.where + "' holds " + std::to_string(a.n) + " strings of " +
                        std::to_string(size - 1) +
                        " bytes: not a string attribute bipedmc writes (the file is damaged)");
  H5Id mem = owned(H5Tcopy(H5T_C_S1), H5Tclose, "make a string type for", a.where);
  check(H5Tset_size(mem.get(), size), "make a string type for", a.where);
  check(H5Tset_strpad(mem.get(), H5T_STR_NULLTERM), "make a string type for", a.where);
  const H5T_cset_t cset = H5Tget_cset(a.type.get());
  if (cset < 0) fail("read the type of attribute", a.where);
  check(H5Tset_cset(mem.get(), cset), "make a string type for", a.where);
  std::vector<char> buf(a.n * size, '\0');
  check(H5Aread(a.attr.get(), mem.get(), buf.data()), "read attribute", a.where);
  for (hsize_t i = 0; i < a.n; ++i)
    out.emplace_back(buf.data() + i * size);
  return out;
}

template <class T>
std::vector<T> read_numeric_attribute(hid_t obj, const std::string& where, const std::string& name) {
  OpenAttribute a = open_attribute(obj, where, name);
  const H5T_class_t cls = H5Tget_class(a.type.get());
  if (cls != H5T_INTEGER && cls != H5T_FLOAT)
    throw std::runtime_error("HDF5: attribute '" + a.where + "' is not numeric");
  std::vector<T> out(a.n);
  if (a.n > 0) check(H5Aread(a.attr.get(), Traits<T>::mem(), out.data()), "read attribute", a.where);
  return out;
}

template <class T> T single(std::vector<T> values, const std::string& where, const std::string& name) {
  if (values.size() != 1)
    throw std::runtime_error("HDF5: attribute '" + attribute_where(where, name) + "' has " +
                             std::to_string(values.size()) + " elements, expected 1");
  return values.front();
}

herr_t collect_attribute_name(hid_t, const char* name, const H5A_info_t*, void* client) {
  static_cast<std::vector<std::string>*>(client)->emplace_back(name);
  return 0;
}

// ---------------------------------------------------------------------------------------
// Datasets

template <class T>
H5Id create_dataset(hid_t loc, const std::string& name, const std::string& where, const T* data,
                    const std::vector<hsize_t>& dims, const DatasetOptions& options) {
  const hsize_t total = product(dims);
  if (total > 0 && data == nullptr) throw std::invalid_argument("null data for dataset '" + where + "'");
  H5Id space = simple_space(dims, nullptr, where);
  const bool checksum = checksummed_file(loc, where);
  H5Id dcpl = object_plist(H5P_DATASET_CREATE, where, checksum);
  if (total * sizeof(T) > options.contiguous_max_bytes && !dims.empty()) {
    std::vector<hsize_t> chunk = dims;
    const hsize_t row_bytes = product(std::vector<hsize_t>(dims.begin() + 1, dims.end())) * sizeof(T);
    chunk[0] = std::clamp<hsize_t>(options.chunk_bytes / std::max<hsize_t>(row_bytes, 1), 1, dims[0]);
    set_chunking(dcpl.get(), chunk, options.deflate_level, checksum, where);
  } else if (checksum && total > 0) {
    set_chunking(dcpl.get(), dims, 0, true, where); // one chunk: the dataset and its checksum
  }
  H5Id lcpl = link_plist(where);
  H5Id dset = owned(
      H5Dcreate2(loc, name.c_str(), Traits<T>::file(), space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
      H5Dclose, "create dataset", where);
  if (total > 0)
    check(H5Dwrite(dset.get(), Traits<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset",
          where);
  return dset;
}

template <class T> H5Array<T> read_dataset(hid_t dset, const std::string& where) {
  H5Id space = owned(H5Dget_space(dset), H5Sclose, "read the shape of dataset", where);
  H5Array<T> out;
  out.shape = space_dims(space.get(), where);
  out.values.resize(product(out.shape));
  if (!out.values.empty())
    check(H5Dread(dset, Traits<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.values.data()), "read dataset",
          where);
  return out;
}

template <class T>
void append_dataset_rows(hid_t dset, const std::string& where, const T* data, hsize_t rows, hsize_t cols) {
  H5Id type = owned(H5Dget_type(dset), H5Tclose, "read the type of dataset", where);
  if (H5Tget_class(type.get()) != Traits<T>::kClass)
    throw std::invalid_argument("append_rows: element type does not match dataset '" + where + "'");
  H5Id space = owned(H5Dget_space(dset), H5Sclose, "read the shape of dataset", where);
  std::vector<hsize_t> dims = space_dims(space.get(), where);
  const bool shape_ok = (dims.size() == 1 && cols == 1) || (dims.size() == 2 && dims[1] == cols);
  if (!shape_ok)
    throw std::invalid_argument("append_rows: " + std::to_string(cols) + " columns do not fit dataset '" +
                                where + "'");
  if (rows == 0) return;
  if (data == nullptr) throw std::invalid_argument("append_rows: null data for dataset '" + where + "'");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = dims[0];
  count[0] = rows;
  dims[0] += rows;
  check(H5Dset_extent(dset, dims.data()), "extend dataset", where);
  space = owned(H5Dget_space(dset), H5Sclose, "read the shape of dataset", where);
  check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
        "select rows of dataset", where);
  H5Id mem_space = simple_space(count, nullptr, where);
  check(H5Dwrite(dset, Traits<T>::mem(), mem_space.get(), space.get(), H5P_DEFAULT, data),
        "append to dataset", where);
}

/// Selects rows [first, first + rows) of a 1-D or 2-D dataset with `cols` columns.
struct RowSelection {
  H5Id file_space;
  H5Id mem_space;
};

RowSelection select_rows(hid_t dset, const std::string& where, hsize_t first, hsize_t rows, hsize_t cols) {
  H5Id space = owned(H5Dget_space(dset), H5Sclose, "read the shape of dataset", where);
  const std::vector<hsize_t> dims = space_dims(space.get(), where);
  const bool shape_ok = (dims.size() == 1 && cols == 1) || (dims.size() == 2 && dims[1] == cols);
  if (!shape_ok)
    throw std::invalid_argument(std::to_string(cols) + " columns do not fit dataset '" + where + "'");
  if (first + rows > dims[0])
    throw std::out_of_range("rows " + std::to_string(first) + ".." + std::to_string(first + rows) +
                            " are outside dataset '" + where + "' of " + std::to_string(dims[0]) + " rows");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = first;
  count[0] = rows;
  check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
        "select rows of dataset", where);
  return {std::move(space), simple_space(count, nullptr, where)};
}

template <class T>
void write_dataset_rows(hid_t dset, const std::string& where, hsize_t first, const T* data, hsize_t rows,
                        hsize_t cols) {
  if (rows == 0) return;
  const RowSelection sel = select_rows(dset, where, first, rows, cols);
  check(H5Dwrite(dset, Traits<T>::mem(), sel.mem_space.get(), sel.file_space.get(), H5P_DEFAULT, data),
        "write rows of dataset", where);
}

template <class T>
void read_dataset_rows(hid_t dset, const std::string& where, hsize_t first, T* data, hsize_t rows,
                       hsize_t cols) {
  if (rows == 0) return;
  const RowSelection sel = select_rows(dset, where, first, rows, cols);
  check(H5Dread(dset, Traits<T>::mem(), sel.mem_space.get(), sel.file_space.get(), H5P_DEFAULT, data),
        "read rows of dataset", where);
}

/// Early-allocated dataset filled with `fill` at creation: chunks of chunk_rows rows (0: about
/// 64 kB) with Fletcher-32 in a checksummed file, contiguous in a file of the earliest format.
H5Id create_fixed(hid_t loc, const std::string& name, const std::string& where, hid_t file_type,
                  hid_t mem_type, hsize_t rows, hsize_t cols, const void* fill, hsize_t chunk_rows) {
  const std::vector<hsize_t> dims = cols == 0 ? std::vector<hsize_t>{rows} : std::vector<hsize_t>{rows, cols};
  H5Id space = simple_space(dims, nullptr, where);
  const bool checksum = checksummed_file(loc, where);
  H5Id dcpl = object_plist(H5P_DATASET_CREATE, where, checksum);
  if (checksum && product(dims) > 0) {
    std::vector<hsize_t> chunk = dims;
    if (chunk_rows == 0) {
      const std::size_t row_bytes = (cols == 0 ? 1 : cols) * H5Tget_size(file_type);
      chunk_rows = DatasetOptions().chunk_bytes / std::max<std::size_t>(row_bytes, 1);
    }
    chunk[0] = std::clamp<hsize_t>(chunk_rows, 1, rows);
    set_chunking(dcpl.get(), chunk, 0, true, where);
  } else {
    check(H5Pset_layout(dcpl.get(), H5D_CONTIGUOUS), "set the layout of", where);
  }
  check(H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_EARLY), "set the allocation of", where);
  check(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_ALLOC), "set the fill time of", where);
  check(H5Pset_fill_value(dcpl.get(), mem_type, fill), "set the fill value of", where);
  H5Id lcpl = link_plist(where);
  return owned(H5Dcreate2(loc, name.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
               H5Dclose, "create dataset", where);
}

H5Id fixed_string_type(std::size_t width, const std::string& where) {
  H5Id type = owned(H5Tcopy(H5T_C_S1), H5Tclose, "make a string type for", where);
  check(H5Tset_size(type.get(), width), "make a string type for", where);
  check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), "make a string type for", where);
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "make a string type for", where);
  return type;
}

// ---------------------------------------------------------------------------------------
// The probe of a file before it is opened
//
// HDF5 1.10 does not checksum its global heap, where variable-length strings (the string
// attributes of files written before issue #31) live, and reading a damaged global-heap object
// can crash the library (a memcpy of a damaged length in H5HG_read) instead of failing.  So
// every file is first read by a child process: it opens the file, visits every object and reads
// every attribute.  A child that dies
// of a signal means the file is damaged where HDF5 cannot tell: the open is refused (exit 2).
// HDF5 errors in the child are not its business (the open itself reports them).  Not a
// guarantee: a damaged object size makes H5HG_read copy past its buffer, which crashes or not
// depending on the process's memory, so the child may survive what the reader then does not.

herr_t probe_attribute(hid_t obj, const char* name, const H5A_info_t*, void*) {
  const hid_t attr = H5Aopen(obj, name, H5P_DEFAULT);
  if (attr < 0) return 0;
  const hid_t type = H5Aget_type(attr), space = H5Aget_space(attr);
  const hid_t mem = type >= 0 ? H5Tget_native_type(type, H5T_DIR_ASCEND) : -1;
  const hssize_t n = space >= 0 ? H5Sget_simple_extent_npoints(space) : -1;
  if (mem >= 0 && n > 0 && n < (1 << 24)) {
    std::vector<unsigned char> buf(static_cast<std::size_t>(n) * std::max<std::size_t>(H5Tget_size(mem), 1));
    if (H5Aread(attr, mem, buf.data()) >= 0 &&
        (H5Tdetect_class(mem, H5T_VLEN) > 0 || H5Tis_variable_str(mem) > 0))
      H5Dvlen_reclaim(mem, space, H5P_DEFAULT, buf.data());
  }
  if (mem >= 0) H5Tclose(mem);
  if (type >= 0) H5Tclose(type);
  if (space >= 0) H5Sclose(space);
  H5Aclose(attr);
  return 0;
}

herr_t probe_object(hid_t root, const char* name, const H5O_info_t*, void*) {
  const hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
  if (obj < 0) return 0;
  H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr, probe_attribute, nullptr);
  H5Oclose(obj);
  return 0;
}

/// True when reading the metadata of `path` (every object, every attribute) kills the process.
bool probe_crashes(const std::string& path, hid_t fapl) {
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) return false; // no probe possible: the open goes on unprobed
  if (child == 0) {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
    if (f >= 0) H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, probe_object, nullptr, H5O_INFO_BASIC);
    ::_exit(0);
  }
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFSIGNALED(status);
}

} // namespace

// ---------------------------------------------------------------------------------------
// H5Id

H5Id::H5Id(H5Id&& other) noexcept : id_(other.id_), closer_(other.closer_) {
  other.id_ = -1;
}

H5Id& H5Id::operator=(H5Id&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = other.id_;
    closer_ = other.closer_;
    other.id_ = -1;
  }
  return *this;
}

herr_t H5Id::close() noexcept {
  herr_t status = 0;
  if (id_ >= 0 && closer_ != nullptr) status = closer_(id_);
  if (status < 0) g_close_failed.store(true); // see close_library_at_exit
  id_ = -1;
  return status;
}

// ---------------------------------------------------------------------------------------
// H5Object

H5Object::H5Object(H5Id id, std::string file, std::string path)
    : id_(std::move(id)), file_(std::move(file)), path_(std::move(path)), where_(file_ + ":" + path_) {}

std::string H5Object::child_path(const std::string& name) const {
  return path_ == "/" ? "/" + name : path_ + "/" + name;
}

std::string H5Object::child_where(const std::string& name) const {
  return file_ + ":" + child_path(name);
}

void H5Object::write_string_attribute(const std::string& name, const std::string& value) {
  write_string_attribute_impl(id(), where_, name, {value}, true);
}

void H5Object::write_strings_attribute(const std::string& name, const std::vector<std::string>& values) {
  write_string_attribute_impl(id(), where_, name, values, false);
}

void H5Object::write_int_attribute(const std::string& name, std::int64_t value) {
  write_numeric_attribute(id(), where_, name, &value, {});
}

void H5Object::write_ints_attribute(const std::string& name, const std::vector<std::int64_t>& values) {
  write_numeric_attribute(id(), where_, name, values.data(), {values.size()});
}

void H5Object::write_double_attribute(const std::string& name, double value) {
  write_numeric_attribute(id(), where_, name, &value, {});
}

void H5Object::write_doubles_attribute(const std::string& name, const std::vector<double>& values) {
  write_numeric_attribute(id(), where_, name, values.data(), {values.size()});
}

bool H5Object::has_attribute(const std::string& name) const {
  const htri_t exists = H5Aexists(id(), name.c_str());
  if (exists < 0) fail("look up attribute", attribute_where(where_, name));
  return exists > 0;
}

std::vector<std::string> H5Object::attribute_names() const {
  std::vector<std::string> names;
  check(H5Aiterate2(id(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attribute_name, &names),
        "list the attributes of", where_);
  return names;
}

std::string H5Object::read_string_attribute(const std::string& name) const {
  return single(read_strings_impl(id(), where_, name), where_, name);
}

std::vector<std::string> H5Object::read_strings_attribute(const std::string& name) const {
  return read_strings_impl(id(), where_, name);
}

std::int64_t H5Object::read_int_attribute(const std::string& name) const {
  return single(read_numeric_attribute<std::int64_t>(id(), where_, name), where_, name);
}

std::vector<std::int64_t> H5Object::read_ints_attribute(const std::string& name) const {
  return read_numeric_attribute<std::int64_t>(id(), where_, name);
}

double H5Object::read_double_attribute(const std::string& name) const {
  return single(read_numeric_attribute<double>(id(), where_, name), where_, name);
}

std::vector<double> H5Object::read_doubles_attribute(const std::string& name) const {
  return read_numeric_attribute<double>(id(), where_, name);
}

// ---------------------------------------------------------------------------------------
// H5Dataset

std::vector<hsize_t> H5Dataset::shape() const {
  H5Id space = owned(H5Dget_space(id()), H5Sclose, "read the shape of dataset", where_);
  return space_dims(space.get(), where_);
}

hsize_t H5Dataset::rows() const {
  const std::vector<hsize_t> dims = shape();
  return dims.empty() ? 1 : dims[0];
}

H5Array<double> H5Dataset::read_doubles() const {
  return read_dataset<double>(id(), where_);
}

H5Array<std::int64_t> H5Dataset::read_ints() const {
  return read_dataset<std::int64_t>(id(), where_);
}

void H5Dataset::append_rows(const double* data, hsize_t rows, hsize_t cols) {
  append_dataset_rows(id(), where_, data, rows, cols);
}

void H5Dataset::append_rows(const std::int64_t* data, hsize_t rows, hsize_t cols) {
  append_dataset_rows(id(), where_, data, rows, cols);
}

void H5Dataset::write_rows(hsize_t first, const double* data, hsize_t rows, hsize_t cols) {
  write_dataset_rows(id(), where_, first, data, rows, cols);
}

void H5Dataset::write_rows(hsize_t first, const std::int64_t* data, hsize_t rows, hsize_t cols) {
  write_dataset_rows(id(), where_, first, data, rows, cols);
}

void H5Dataset::read_rows(hsize_t first, double* data, hsize_t rows, hsize_t cols) const {
  read_dataset_rows(id(), where_, first, data, rows, cols);
}

void H5Dataset::read_rows(hsize_t first, std::int64_t* data, hsize_t rows, hsize_t cols) const {
  read_dataset_rows(id(), where_, first, data, rows, cols);
}

void H5Dataset::write_string_rows(hsize_t first, const std::vector<std::string>& rows) {
  if (rows.empty()) return;
  H5Id type = owned(H5Dget_type(id()), H5Tclose, "read the type of dataset", where_);
  const std::size_t width = H5Tget_size(type.get());
  std::vector<char> buf(width * rows.size(), '\0');
  for (std::size_t i = 0; i < rows.size(); ++i)
    rows[i].copy(buf.data() + i * width, std::min(width, rows[i].size()));
  const RowSelection sel = select_rows(id(), where_, first, rows.size(), 1);
  check(H5Dwrite(id(), type.get(), sel.mem_space.get(), sel.file_space.get(), H5P_DEFAULT, buf.data()),
        "write rows of dataset", where_);
}

std::vector<std::string> H5Dataset::read_string_rows(hsize_t first, hsize_t rows) const {
  H5Id type = owned(H5Dget_type(id()), H5Tclose, "read the type of dataset", where_);
  const std::size_t width = H5Tget_size(type.get());
  std::vector<char> buf(width * rows, '\0');
  std::vector<std::string> out;
  if (rows == 0) return out;
  const RowSelection sel = select_rows(id(), where_, first, rows, 1);
  check(H5Dread(id(), type.get(), sel.mem_space.get(), sel.file_space.get(), H5P_DEFAULT, buf.data()),
        "read rows of dataset", where_);
  for (hsize_t i = 0; i < rows; ++i) {
    const char* p = buf.data() + i * width;
    out.emplace_back(p, std::find(p, p + width, '\0'));
  }
  return out;
}

bool H5Dataset::has_checksum() const {
  const H5Id dcpl = owned(H5Dget_create_plist(id()), H5Pclose, "read the layout of dataset", where_);
  const int n = H5Pget_nfilters(dcpl.get());
  if (n < 0) fail("read the filters of dataset", where_);
  for (int k = 0; k < n; ++k) {
    unsigned flags = 0, config = 0;
    std::size_t nelem = 0;
    const H5Z_filter_t filter =
        H5Pget_filter2(dcpl.get(), static_cast<unsigned>(k), &flags, &nelem, nullptr, 0, nullptr, &config);
    if (filter == H5Z_FILTER_FLETCHER32) return true;
  }
  return false;
}

std::vector<std::pair<hsize_t, hsize_t>> H5Dataset::damaged_chunk_rows() const {
  std::vector<std::pair<hsize_t, hsize_t>> out;
  if (!has_checksum()) return out;
  const H5Id dcpl = owned(H5Dget_create_plist(id()), H5Pclose, "read the layout of dataset", where_);
  const H5Id space = owned(H5Dget_space(id()), H5Sclose, "read the shape of dataset", where_);
  const std::vector<hsize_t> dims = space_dims(space.get(), where_);
  if (dims.empty() || dims.size() > 2 || dims[0] == 0) return out;
  std::vector<hsize_t> chunk(dims.size(), 0);
  if (H5Pget_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) != static_cast<int>(dims.size()))
    fail("read the chunks of dataset", where_);
  const hsize_t cols = dims.size() == 2 ? dims[1] : 1;
  if ((dims.size() == 2 && chunk[1] != cols) || chunk[0] == 0)
    throw std::runtime_error("HDF5: dataset '" + where_ + "' is not chunked by whole rows");
  const H5Id type = owned(H5Dget_type(id()), H5Tclose, "read the type of dataset", where_);
  const std::size_t row_bytes = H5Tget_size(type.get()) * static_cast<std::size_t>(cols);
  std::vector<unsigned char> buf;
  for (hsize_t first = 0; first < dims[0]; first += chunk[0]) {
    const hsize_t rows = std::min(chunk[0], dims[0] - first);
    buf.assign(static_cast<std::size_t>(rows) * row_bytes, 0);
    const RowSelection sel = select_rows(id(), where_, first, rows, cols);
    if (H5Dread(id(), type.get(), sel.mem_space.get(), sel.file_space.get(), H5P_DEFAULT, buf.data()) >= 0)
      continue;
    bool damaged = false;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, find_checksum_error, &damaged);
    if (!damaged) fail("read rows of dataset", where_);
    H5Eclear2(H5E_DEFAULT);
    out.emplace_back(first, first + rows);
  }
  return out;
}

void H5Dataset::refill_rows(hsize_t first, hsize_t rows) {
  if (rows == 0) return;
  const H5Id dcpl = owned(H5Dget_create_plist(id()), H5Pclose, "read the layout of dataset", where_);
  const H5Id space = owned(H5Dget_space(id()), H5Sclose, "read the shape of dataset", where_);
  const std::vector<hsize_t> dims = space_dims(space.get(), where_);
  if (dims.empty() || dims.size() > 2)
    throw std::invalid_argument("refill_rows: dataset '" + where_ + "' is not 1-D or 2-D");
  const hsize_t cols = dims.size() == 2 ? dims[1] : 1;
  const H5Id type = owned(H5Dget_type(id()), H5Tclose, "read the type of dataset", where_);
  const std::size_t size = H5Tget_size(type.get());
  std::vector<unsigned char> fill(size, 0);
  H5D_fill_value_t defined = H5D_FILL_VALUE_UNDEFINED;
  check(H5Pfill_value_defined(dcpl.get(), &defined), "read the fill value of dataset", where_);
  if (defined != H5D_FILL_VALUE_UNDEFINED)
    check(H5Pget_fill_value(dcpl.get(), type.get(), fill.data()), "read the fill value of dataset", where_);
  const std::size_t elements = static_cast<std::size_t>(rows * cols);
  std::vector<unsigned char> buf(elements * size);
  for (std::size_t k = 0; k < elements; ++k)
    std::copy(fill.begin(), fill.end(), buf.begin() + static_cast<std::ptrdiff_t>(k * size));
  const RowSelection sel = select_rows(id(), where_, first, rows, cols);
  const H5Id dxpl = owned(H5Pcreate(H5P_DATASET_XFER), H5Pclose, "make a property list for", where_);
  check(H5Pset_edc_check(dxpl.get(), H5Z_DISABLE_EDC), "make a property list for", where_);
  check(H5Dwrite(id(), type.get(), sel.mem_space.get(), sel.file_space.get(), dxpl.get(), buf.data()),
        "write rows of dataset", where_);
}

// ---------------------------------------------------------------------------------------
// H5Group

H5Group H5Group::create_group(const std::string& name) {
  const std::string where = child_where(name);
  H5Id lcpl = link_plist(where);
  H5Id gcpl = object_plist(H5P_GROUP_CREATE, where, checksummed_file(id(), where));
  return H5Group(owned(H5Gcreate2(id(), name.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT), H5Gclose,
                       "create group", where),
                 file_, child_path(name));
}

H5Group H5Group::open_group(const std::string& name) const {
  return H5Group(owned(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), H5Gclose, "open group", child_where(name)),
                 file_, child_path(name));
}

bool H5Group::contains(const std::string& name) const {
  // H5Lexists needs every intermediate link to exist, so test the path prefix by prefix.
  for (std::size_t pos = 0; pos != std::string::npos;) {
    pos = name.find('/', pos + 1);
    const std::string prefix = name.substr(0, pos);
    if (prefix.empty() || H5Lexists(id(), prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  return true;
}

H5Dataset H5Group::write_dataset(const std::string& name, const double* data, hsize_t n,
                                 const DatasetOptions& options) {
  return H5Dataset(create_dataset(id(), name, child_where(name), data, {n}, options), file_,
                   child_path(name));
}

H5Dataset H5Group::write_dataset(const std::string& name, const std::vector<double>& values,
                                 const DatasetOptions& options) {
  return write_dataset(name, values.data(), values.size(), options);
}

H5Dataset H5Group::write_dataset(const std::string& name, const std::int64_t* data, hsize_t n,
                                 const DatasetOptions& options) {
  return H5Dataset(create_dataset(id(), name, child_where(name), data, {n}, options), file_,
                   child_path(name));
}

H5Dataset H5Group::write_dataset(const std::string& name, const double* data, hsize_t rows, hsize_t cols,
                                 const DatasetOptions& options) {
  return H5Dataset(create_dataset(id(), name, child_where(name), data, {rows, cols}, options), file_,
                   child_path(name));
}

H5Dataset H5Group::write_dataset(const std::string& name, const std::int64_t* data, hsize_t rows,
                                 hsize_t cols, const DatasetOptions& options) {
  return H5Dataset(create_dataset(id(), name, child_where(name), data, {rows, cols}, options), file_,
                   child_path(name));
}

H5Dataset H5Group::create_extendible_dataset(const std::string& name, hsize_t ncols, hsize_t chunk_rows,
                                             H5Type type, int deflate_level) {
  const std::string where = child_where(name);
  if (chunk_rows == 0) throw std::invalid_argument("chunk_rows must be > 0 for dataset '" + where + "'");
  const std::vector<hsize_t> dims = ncols == 0 ? std::vector<hsize_t>{0} : std::vector<hsize_t>{0, ncols};
  std::vector<hsize_t> maxdims = dims, chunk = dims;
  maxdims[0] = H5S_UNLIMITED;
  chunk[0] = chunk_rows;
  H5Id space = simple_space(dims, &maxdims, where);
  const bool checksum = checksummed_file(id(), where);
  H5Id dcpl = object_plist(H5P_DATASET_CREATE, where, checksum);
  set_chunking(dcpl.get(), chunk, deflate_level, checksum, where);
  H5Id lcpl = link_plist(where);
  const hid_t file_type = type == H5Type::kDouble ? Traits<double>::file() : Traits<std::int64_t>::file();
  return H5Dataset(
      owned(H5Dcreate2(id(), name.c_str(), file_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
            H5Dclose, "create dataset", where),
      file_, child_path(name));
}

H5Dataset H5Group::create_fixed_dataset(const std::string& name, hsize_t rows, hsize_t cols, double fill,
                                        hsize_t chunk_rows) {
  const std::string where = child_where(name);
  return H5Dataset(create_fixed(id(), name, where, Traits<double>::file(), Traits<double>::mem(), rows, cols,
                                &fill, chunk_rows),
                   file_, child_path(name));
}

H5Dataset H5Group::create_fixed_dataset(const std::string& name, hsize_t rows, hsize_t cols,
                                        std::int64_t fill, hsize_t chunk_rows) {
  const std::string where = child_where(name);
  return H5Dataset(create_fixed(id(), name, where, Traits<std::int64_t>::file(), Traits<std::int64_t>::mem(),
                                rows, cols, &fill, chunk_rows),
                   file_, child_path(name));
}

H5Dataset H5Group::create_fixed_strings(const std::string& name, hsize_t rows, std::size_t width,
                                        hsize_t chunk_rows) {
  const std::string where = child_where(name);
  H5Id type = fixed_string_type(width, where);
  const std::vector<char> fill(width, '\0');
  return H5Dataset(create_fixed(id(), name, where, type.get(), type.get(), rows, 0, fill.data(), chunk_rows),
                   file_, child_path(name));
}

H5Dataset H5Group::open_dataset(const std::string& name) const {
  return H5Dataset(
      owned(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), H5Dclose, "open dataset", child_where(name)), file_,
      child_path(name));
}

// ---------------------------------------------------------------------------------------
// H5File

H5Format set_created_format(H5Format format) {
  return g_created_format.exchange(format);
}

H5File H5File::create(const std::string& path, Create mode) {
  silence_hdf5_errors();
  const unsigned flags = mode == Create::kTruncate ? H5F_ACC_TRUNC : H5F_ACC_EXCL;
  H5Id fapl = owned(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "make a property list for", path);
  H5Id fcpl = owned(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "make a property list for", path);
  // The root group without modification times, as every other object (object_plist): a v2
  // object header stores them, and two writes of the same content a second apart differed.
  check(H5Pset_obj_track_times(fcpl.get(), 0), "make a property list for", path);
  if (g_created_format.load() == H5Format::kChecksummed) {
    check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_LATEST), "set the format of", path);
    set_compact_storage(fcpl.get(), true, path); // the root group's links and attributes
  }
  return H5File(owned(H5Fcreate(path.c_str(), flags, fcpl.get(), fapl.get()), H5Fclose, "create file", path),
                path);
}

H5File H5File::open(const std::string& path, Access access) {
  silence_hdf5_errors();
  const unsigned flags = access == Access::kReadWrite ? H5F_ACC_RDWR : H5F_ACC_RDONLY;
  H5Id fapl = owned(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "make a property list for", path);
  // The consistency flags a killed writer left in a 1.10 superblock are cleared (what h5clear
  // does); two writers of one file are still kept apart by HDF5's file lock.
  hbool_t clear = 1;
  if (H5Pset(fapl.get(), "clear_status_flags", &clear) < 0) H5Eclear2(H5E_DEFAULT);
  if (probe_crashes(path, fapl.get()))
    throw H5DamageError("HDF5: cannot open file '" + path +
                        "': reading its metadata crashes HDF5 (the file is damaged)");
  // A file that cannot be opened is the user's input (missing, not HDF5, cut short): exit 2.
  const hid_t id = H5Fopen(path.c_str(), flags, fapl.get());
  if (id < 0) {
    try {
      fail("open file", path);
    } catch (const H5DamageError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw InputError(e.what());
    }
  }
  H5File file(H5Id(id, H5Fclose), path);
  // Objects added to a 1.10 file get its checksummed headers too.
  if (access == Access::kReadWrite && superblock_version(file.id_.get(), path) >= 3)
    check(H5Fset_libver_bounds(file.id_.get(), H5F_LIBVER_V110, H5F_LIBVER_LATEST), "set the format of",
          path);
  return file;
}

bool H5File::checksummed() const {
  if (!id_.valid()) throw std::runtime_error("HDF5: file '" + path_ + "' is closed");
  return superblock_version(id_.get(), path_) >= 2;
}

std::string H5File::damage_note() const {
  if (checksummed()) return "";
  return "note: " + path_ +
         " is of the earliest HDF5 format (written before bipedmc checksummed its files): it cannot be "
         "checked for damage";
}

H5Group H5File::root() const {
  if (!id_.valid()) throw std::runtime_error("HDF5: file '" + path_ + "' is closed");
  return H5Group(owned(H5Gopen2(id_.get(), "/", H5P_DEFAULT), H5Gclose, "open the root group of", path_),
                 path_, "/");
}

void H5File::flush() {
  if (!id_.valid()) throw std::runtime_error("HDF5: file '" + path_ + "' is closed");
  check(H5Fflush(id_.get(), H5F_SCOPE_GLOBAL), "flush file", path_);
}

void H5File::close() {
  if (!id_.valid()) return;
  const ssize_t open_objects = H5Fget_obj_count(
      id_.get(), H5F_OBJ_DATASET | H5F_OBJ_GROUP | H5F_OBJ_DATATYPE | H5F_OBJ_ATTR | H5F_OBJ_LOCAL);
  if (open_objects < 0) fail("count the open objects of file", path_);
  if (open_objects > 0)
    throw std::runtime_error("HDF5: cannot close file '" + path_ + "': " + std::to_string(open_objects) +
                             " object(s) opened from it are still open");
  check(id_.close(), "close file", path_);
}

} // namespace bipedmc
