#include "io/hdf5_scan.hpp"

#include <algorithm>
#include <cstdint>
#include <exception>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string_view>

namespace bipedmc {

namespace {

/// The innermost message of the HDF5 error stack (then cleared).
herr_t innermost(unsigned n, const H5E_error2_t* err, void* client) {
  if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(client) = err->desc;
  return 0;
}

std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? std::string("unreadable") : reason;
}

/// The global heap collections of the file at `path` ("GCOL", version 1), each walked object by
/// object as HDF5 walks it (H5HG's deserialisation): every object must end inside its collection
/// and the last exactly at its end.  HDF5 1.10.8 checks neither (an assertion only) and then
/// copies a damaged object's size past its buffer; the collections hold the text of string
/// attributes and carry no checksum.  One finding per damaged collection.
std::vector<std::string> global_heap_damage(const std::string& path) {
  std::vector<std::string> found;
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<std::uint64_t>(std::max<std::streamoff>(in.tellg(), 0));
  const auto read_at = [&](std::uint64_t at, std::size_t n) {
    std::vector<char> buf(n);
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    in.read(buf.data(), static_cast<std::streamsize>(n));
    buf.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
    return buf;
  };
  const auto u64 = [](const char* p) {
    std::uint64_t v = 0;
    for (int k = 7; k >= 0; --k)
      v = (v << 8) | static_cast<unsigned char>(p[k]);
    return v;
  };
  const auto u16 = [](const char* p) {
    return static_cast<unsigned>(static_cast<unsigned char>(p[0])) |
           static_cast<unsigned>(static_cast<unsigned char>(p[1])) << 8;
  };
  // The collection at `at`, walked object by object.
  const auto check_collection = [&](std::uint64_t at) {
    const std::vector<char> head = read_at(at, 16);
    if (head.size() < 16) return;
    const std::uint64_t size = u64(head.data() + 8);
    if (size < 16 || size > file_size - at || size > (std::uint64_t{1} << 26)) {
      found.push_back("global heap collection at byte " + std::to_string(at) + ": size " +
                      std::to_string(size) + " does not fit the file (damaged)");
      return;
    }
    const std::vector<char> c = read_at(at, static_cast<std::size_t>(size));
    const std::size_t end = c.size();
    std::size_t p = 16;
    bool ok = end == size;
    while (ok && p < end) {
      if (p + 16 > end) { // too small for an object header: free space
        p = end;
        break;
      }
      const unsigned idx = u16(c.data() + p);
      const std::uint64_t obj = u64(c.data() + p + 8);
      const std::uint64_t need = idx > 0 ? 16 + ((obj + 7) / 8) * 8 : obj;
      if (need == 0 || obj > end || need > end - p)
        ok = false;
      else
        p += static_cast<std::size_t>(need);
    }
    if (!ok || p != end)
      found.push_back("global heap collection at byte " + std::to_string(at) +
                      " (the text of string attributes): an object does not fit it (damaged)");
  };
  // The file in blocks of 8 MB (memory flat in its size), each overlapping the next by the
  // signature's length.
  const std::string signature("GCOL\x01", 5);
  const std::size_t block = 8u << 20;
  for (std::uint64_t first = 0; first < file_size; first += block) {
    const std::vector<char> buf = read_at(first, block + signature.size() - 1);
    const std::string_view view(buf.data(), buf.size());
    for (std::size_t at = 0; (at = view.find(signature, at)) != std::string_view::npos; ++at)
      if (at < block) check_collection(first + at);
  }
  return found;
}

struct Scanner {
  H5Scan scan;

  void finding(const std::string& path, const std::string& what) {
    scan.findings.push_back(path + ": " + what);
  }

  /// Reads every attribute of `obj` (raw bytes in the native type; variable-length data reclaimed).
  bool skip_attributes = false;

  void attributes(hid_t obj, const std::string& path) {
    if (skip_attributes) return;
    H5O_info_t info;
    if (H5Oget_info2(obj, &info, H5O_INFO_NUM_ATTRS) < 0) {
      finding(path, "cannot list the attributes: " + hdf5_reason());
      return;
    }
    for (hsize_t k = 0; k < info.num_attrs; ++k) {
      char name[1024] = "";
      const H5Id attr(H5Aopen_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, k, H5P_DEFAULT, H5P_DEFAULT),
                      H5Aclose);
      if (!attr.valid()) {
        finding(path, "cannot open attribute " + std::to_string(k) + ": " + hdf5_reason());
        continue;
      }
      if (H5Aget_name(attr.get(), sizeof name, name) < 0) H5Eclear2(H5E_DEFAULT);
      const std::string where = path + "@" + name;
      const H5Id type(H5Aget_type(attr.get()), H5Tclose);
      const H5Id space(H5Aget_space(attr.get()), H5Sclose);
      const hssize_t n = space.valid() ? H5Sget_simple_extent_npoints(space.get()) : -1;
      if (!type.valid() || n < 0) {
        finding(where, "cannot read the type or shape: " + hdf5_reason());
        continue;
      }
      const H5Id mem(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
      if (!mem.valid()) {
        finding(where, "cannot read the type: " + hdf5_reason());
        continue;
      }
      const std::size_t size = H5Tget_size(mem.get());
      std::vector<unsigned char> buf(static_cast<std::size_t>(n) * std::max<std::size_t>(size, 1));
      ++scan.attributes;
      if (n > 0 && H5Aread(attr.get(), mem.get(), buf.data()) < 0) {
        finding(where, "cannot read: " + hdf5_reason());
        continue;
      }
      if (n > 0 && H5Tdetect_class(mem.get(), H5T_VLEN) > 0)
        H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data());
      else if (n > 0 && H5Tis_variable_str(mem.get()) > 0)
        H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, buf.data());
      H5Eclear2(H5E_DEFAULT);
    }
  }

  /// Reads dataset `path` whole, a block of rows at a time.
  void dataset(hid_t dset, const std::string& path) {
    const H5Id type(H5Dget_type(dset), H5Tclose);
    const H5Id space(H5Dget_space(dset), H5Sclose);
    const H5Id dcpl(H5Dget_create_plist(dset), H5Pclose);
    if (!type.valid() || !space.valid() || !dcpl.valid()) {
      finding(path, "cannot read the type, shape or layout: " + hdf5_reason());
      return;
    }
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0 || rank > 8) {
      finding(path, "cannot read the shape: " + hdf5_reason());
      return;
    }
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) {
      finding(path, "cannot read the shape: " + hdf5_reason());
      return;
    }
    hsize_t points = 1;
    for (hsize_t d : dims)
      points *= d;
    bool checksum = false;
    const int filters = H5Pget_nfilters(dcpl.get());
    for (int k = 0; k < filters; ++k) {
      unsigned flags = 0, config = 0;
      std::size_t nelem = 0;
      if (H5Pget_filter2(dcpl.get(), static_cast<unsigned>(k), &flags, &nelem, nullptr, 0, nullptr,
                         &config) == H5Z_FILTER_FLETCHER32)
        checksum = true;
    }
    H5Eclear2(H5E_DEFAULT);
    ++scan.datasets;
    if (points == 0) return;
    if (!checksum) ++scan.unchecked_datasets;
    const H5Id mem(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
    if (!mem.valid()) {
      finding(path, "cannot read the type: " + hdf5_reason());
      return;
    }
    const bool vlen = H5Tdetect_class(mem.get(), H5T_VLEN) > 0 || H5Tis_variable_str(mem.get()) > 0;
    H5Eclear2(H5E_DEFAULT);
    const std::size_t size = std::max<std::size_t>(H5Tget_size(mem.get()), 1);
    hsize_t row_points = 1;
    for (std::size_t d = 1; d < dims.size(); ++d)
      row_points *= dims[d];
    const hsize_t rows = dims.empty() ? 1 : dims[0];
    const hsize_t block =
        std::max<hsize_t>(1, (8u << 20) / std::max<hsize_t>(1, row_points * static_cast<hsize_t>(size)));
    std::vector<unsigned char> buf;
    for (hsize_t first = 0; first < rows; first += block) {
      const hsize_t count = std::min(block, rows - first);
      buf.assign(static_cast<std::size_t>(count * row_points) * size, 0);
      herr_t status;
      if (dims.empty()) {
        status = H5Dread(dset, mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
      } else {
        std::vector<hsize_t> start(dims.size(), 0), cnt = dims;
        start[0] = first;
        cnt[0] = count;
        const H5Id fspace(H5Dget_space(dset), H5Sclose);
        const H5Id mspace(H5Screate_simple(rank, cnt.data(), nullptr), H5Sclose);
        status = fspace.valid() && mspace.valid() &&
                         H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(),
                                             nullptr) >= 0
                     ? H5Dread(dset, mem.get(), mspace.get(), fspace.get(), H5P_DEFAULT, buf.data())
                     : -1;
        if (status >= 0 && vlen) H5Dvlen_reclaim(mem.get(), mspace.get(), H5P_DEFAULT, buf.data());
      }
      if (status < 0) {
        finding(path, "cannot read rows " + std::to_string(first) + ".." + std::to_string(first + count) +
                          ": " + hdf5_reason());
        return;
      }
    }
  }

  void group(hid_t g, const std::string& path) {
    ++scan.groups;
    attributes(g, path);
    H5G_info_t info;
    if (H5Gget_info(g, &info) < 0) {
      finding(path, "cannot list the members: " + hdf5_reason());
      return;
    }
    for (hsize_t k = 0; k < info.nlinks; ++k) {
      char name[1024] = "";
      if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT) < 0) {
        finding(path, "cannot read the name of member " + std::to_string(k) + ": " + hdf5_reason());
        continue;
      }
      const std::string child = (path == "/" ? "/" : path + "/") + name;
      H5O_info_t oinfo;
      if (H5Oget_info_by_name2(g, name, &oinfo, H5O_INFO_BASIC, H5P_DEFAULT) < 0) {
        finding(child, "cannot open: " + hdf5_reason());
        continue;
      }
      if (oinfo.type == H5O_TYPE_GROUP) {
        const H5Id sub(H5Gopen2(g, name, H5P_DEFAULT), H5Gclose);
        if (!sub.valid()) {
          finding(child, "cannot open: " + hdf5_reason());
          continue;
        }
        group(sub.get(), child);
      } else if (oinfo.type == H5O_TYPE_DATASET) {
        const H5Id d(H5Dopen2(g, name, H5P_DEFAULT), H5Dclose);
        if (!d.valid()) {
          finding(child, "cannot open: " + hdf5_reason());
          continue;
        }
        attributes(d.get(), child);
        dataset(d.get(), child);
      } else {
        finding(child, "is neither a group nor a dataset");
      }
    }
  }
};

} // namespace

H5Scan scan_hdf5_file(const H5File& file) {
  Scanner s;
  s.scan.checksummed = file.checksummed();
  // A damaged global heap first: reading the attributes of such a file can crash HDF5.
  s.scan.findings = global_heap_damage(file.path());
  s.scan.heap_damaged = !s.scan.findings.empty();
  s.skip_attributes = s.scan.heap_damaged;
  const H5Group root = file.root();
  s.group(root.id(), "/");
  H5Eclear2(H5E_DEFAULT);
  return s.scan;
}

} // namespace bipedmc
