#include "io/hdf5_scan.hpp"

#include "io/global_heap_check.hpp"

#include <algorithm>
#include <cstdint>
#include <exception>
#include <iterator>
#include <stdexcept>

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
