// Thin RAII layer over the HDF5 C API: files, groups, datasets and attributes.
//
// * Every HDF5 failure becomes a std::runtime_error whose message names the file and
//   object ("HDF5: cannot open dataset 'theta' in '/out/run.h5:/trajectory': ...", with
//   the innermost entry of the HDF5 error stack appended).  HDF5's automatic printing of
//   its error stack is switched off (H5Eset_auto2) when a file is created or opened.
// * Datasets are stored little-endian (IEEE f64 / i64), read back in native types, row
//   major: an N x k dataset is a contiguous buffer of N*k values, row after row.
// * String attributes (scalar and 1-D) are fixed-length UTF-8, null padded, as wide as their
//   longest string (issue #31): their text is in the object header, which the 1.10 format
//   checksums (h5py reads them as bytes: .decode()).  A text of more than 48 kB (an object
//   header message holds at most 64 kB) is variable-length, in the global heap.  Readers accept
//   both; a variable-length string is read only after the file's global heap was walked and
//   found sound (io/global_heap_check.hpp): a damaged one is a refusal (H5DamageError), not a
//   crash.  Embedded NULs are not supported.
// * Object modification times are not recorded, so the same content gives the same bytes.
// * HDF5 here is the serial library: use one thread per file (or a lock around all calls).
// * Files are created in the HDF5 1.10 format (libver bounds v110..latest: superblock, object
//   headers and chunk indexes carry checksums) and every non-empty dataset is chunked with the
//   Fletcher-32 filter, so that a damaged byte is an error on read (H5DamageError), never a
//   wrong number (issue #31).  A file of the earliest format (written before) stays readable:
//   H5File::checksummed() says it cannot be checked for damage.  Objects added to an open file
//   follow its format.
// * A file of the 1.10 format left "open for write" by a killed process (its superblock's
//   consistency flags) is opened as any other: the flags are cleared on open (h5clear's
//   property), so that a killed campaign can be resumed.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "base/errors.hpp"

namespace bipedmc {

/// The on-disk format of the files H5File::create makes.
enum class H5Format {
  kChecksummed, ///< HDF5 1.10 format, metadata checksums, datasets chunked with Fletcher-32 (the default)
  kEarliest,    ///< the format before issue #31: earliest libver, contiguous datasets, no checksum
};

/// Sets the format of the files this process creates from now on and returns the previous one.
/// kEarliest exists for the tests and the benchmark that compare the two formats; commands
/// never set it.
H5Format set_created_format(H5Format format);

/// A checksum of the file failed on read (Fletcher-32 of a dataset chunk, or a metadata
/// checksum), or the file is shorter than its superblock says: the file is damaged.  An input
/// error (exit 2); what() names the file and object.
class H5DamageError : public InputError {
public:
  using InputError::InputError;
};

/// Owns one HDF5 identifier and closes it on destruction.  Move-only.
class H5Id {
public:
  using Closer = herr_t (*)(hid_t);

  H5Id() = default;
  H5Id(hid_t id, Closer closer) noexcept : id_(id), closer_(closer) {}
  ~H5Id() { reset(); }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  H5Id(H5Id&& other) noexcept;
  H5Id& operator=(H5Id&& other) noexcept;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Closes the identifier now; returns the closer's status (negative on failure, 0 if nothing to close).
  herr_t close() noexcept;
  void reset() noexcept { (void)close(); }

private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

/// Element types of the datasets this layer writes.
enum class H5Type { kDouble, kInt64 };

/// Storage layout of a fixed-size dataset written in one go.
struct DatasetOptions {
  /// Datasets of at most this many bytes are stored contiguous, larger ones chunked.
  std::size_t contiguous_max_bytes = 64 * 1024;
  /// Target size of one chunk (whole rows) of a chunked dataset.
  std::size_t chunk_bytes = 64 * 1024;
  /// Deflate level (0..9) of chunked datasets, 0 = uncompressed; shuffle is added with deflate.
  int deflate_level = 4;
};

/// A dataset read back: its shape (rank 0, 1 or 2) and its values in row-major order.
template <class T> struct H5Array {
  std::vector<hsize_t> shape;
  std::vector<T> values;

  /// Rows of a 1-D or 2-D dataset (1 for a scalar).
  std::size_t rows() const { return shape.empty() ? 1 : static_cast<std::size_t>(shape[0]); }
  /// Columns of a 2-D dataset (1 for 0-D and 1-D).
  std::size_t cols() const { return shape.size() < 2 ? 1 : static_cast<std::size_t>(shape[1]); }
  const T& operator()(std::size_t row, std::size_t col) const { return values[row * cols() + col]; }
};

/// A group or a dataset: something that carries attributes.  Writing an attribute
/// that already exists replaces it.
class H5Object {
public:
  hid_t id() const { return id_.get(); }
  /// "file:/object/path", used in error messages.
  const std::string& where() const { return where_; }
  /// Path of the object inside its file ("/" for the root group).
  const std::string& path() const { return path_; }

  void write_string_attribute(const std::string& name, const std::string& value);
  void write_strings_attribute(const std::string& name, const std::vector<std::string>& values);
  void write_int_attribute(const std::string& name, std::int64_t value);
  void write_ints_attribute(const std::string& name, const std::vector<std::int64_t>& values);
  void write_double_attribute(const std::string& name, double value);
  void write_doubles_attribute(const std::string& name, const std::vector<double>& values);

  bool has_attribute(const std::string& name) const;
  std::vector<std::string> attribute_names() const;
  std::string read_string_attribute(const std::string& name) const;
  std::vector<std::string> read_strings_attribute(const std::string& name) const;
  std::int64_t read_int_attribute(const std::string& name) const;
  std::vector<std::int64_t> read_ints_attribute(const std::string& name) const;
  double read_double_attribute(const std::string& name) const;
  std::vector<double> read_doubles_attribute(const std::string& name) const;

protected:
  H5Object(H5Id id, std::string file, std::string path);
  /// Description of a child object for error messages.
  std::string child_where(const std::string& name) const;
  std::string child_path(const std::string& name) const;

  H5Id id_;
  std::string file_;
  std::string path_;
  std::string where_;
};

/// An open dataset.
class H5Dataset : public H5Object {
public:
  std::vector<hsize_t> shape() const;
  /// Number of rows (first dimension; 1 for a scalar dataset).
  hsize_t rows() const;

  H5Array<double> read_doubles() const;
  H5Array<std::int64_t> read_ints() const;

  /// Appends `rows` rows of `cols` values (row major) to an extendible dataset made by
  /// H5Group::create_extendible_dataset; `cols` must match its column count (1 for 1-D).
  void append_rows(const double* data, hsize_t rows, hsize_t cols);
  void append_rows(const std::int64_t* data, hsize_t rows, hsize_t cols);
  /// Overwrites rows [first, first + rows) of a 1-D or 2-D dataset of cols columns.
  void write_rows(hsize_t first, const double* data, hsize_t rows, hsize_t cols);
  void write_rows(hsize_t first, const std::int64_t* data, hsize_t rows, hsize_t cols);
  /// True when the dataset's data carries the Fletcher-32 checksum (chunked with the filter).
  bool has_checksum() const;
  /// Rows [first, last) of every chunk whose stored data fails its Fletcher-32 checksum, in row
  /// order (empty for a dataset without checksum).  Reads the dataset chunk by chunk; a failure
  /// other than a checksum throws.  Chunks must hold whole rows (what this layer writes).
  std::vector<std::pair<hsize_t, hsize_t>> damaged_chunk_rows() const;
  /// Overwrites rows [first, first + rows) with the dataset's fill value without checking the
  /// checksum of the chunks they fall in (H5Pset_edc_check off): the repair of a chunk torn by a
  /// killed write (campaign --resume).  Rows of such a chunk outside the range keep bytes that
  /// were never checked: give whole chunks (damaged_chunk_rows).
  void refill_rows(hsize_t first, hsize_t rows);
  /// Reads rows [first, first + rows) into a row-major buffer of rows * cols values.
  void read_rows(hsize_t first, double* data, hsize_t rows, hsize_t cols) const;
  void read_rows(hsize_t first, std::int64_t* data, hsize_t rows, hsize_t cols) const;
  /// Rows of a fixed-length string dataset (see H5Group::create_fixed_strings): each string is
  /// cut to the dataset's width.
  void write_string_rows(hsize_t first, const std::vector<std::string>& rows);
  std::vector<std::string> read_string_rows(hsize_t first, hsize_t rows) const;

private:
  friend class H5Group;
  using H5Object::H5Object;
};

/// An open group (the root group of a file included).
class H5Group : public H5Object {
public:
  H5Group create_group(const std::string& name);
  H5Group open_group(const std::string& name) const;
  /// True when `name` (a relative path, "a/b" allowed) names an existing link.
  bool contains(const std::string& name) const;

  /// 1-D dataset of n values.
  H5Dataset write_dataset(const std::string& name, const double* data, hsize_t n,
                          const DatasetOptions& options = {});
  H5Dataset write_dataset(const std::string& name, const std::vector<double>& values,
                          const DatasetOptions& options = {});
  H5Dataset write_dataset(const std::string& name, const std::int64_t* data, hsize_t n,
                          const DatasetOptions& options = {});
  /// 2-D rows x cols dataset from a row-major buffer.
  H5Dataset write_dataset(const std::string& name, const double* data, hsize_t rows, hsize_t cols,
                          const DatasetOptions& options = {});
  H5Dataset write_dataset(const std::string& name, const std::int64_t* data, hsize_t rows, hsize_t cols,
                          const DatasetOptions& options = {});

  /// Empty dataset of 0 x ncols (ncols = 0: 1-D of length 0), unlimited in rows,
  /// chunked by chunk_rows rows, deflated at deflate_level (0 = off); grow it with
  /// H5Dataset::append_rows.
  H5Dataset create_extendible_dataset(const std::string& name, hsize_t ncols, hsize_t chunk_rows,
                                      H5Type type = H5Type::kDouble, int deflate_level = 4);

  /// A dataset of fixed shape rows x cols (cols == 0: 1-D) whose storage is allocated and
  /// filled with `fill` when it is created: chunks of `chunk_rows` rows (0: about 64 kB) with
  /// Fletcher-32 in a checksummed file, contiguous in a file of the earliest format.  Writing
  /// rows later changes raw data only, never the file's metadata (every chunk is allocated at
  /// creation and keeps its size, data plus a 4-byte checksum): a process killed during such a
  /// write leaves the file readable (the campaign store relies on this; its chunks are its
  /// write blocks, so a write never rewrites rows of another block).
  H5Dataset create_fixed_dataset(const std::string& name, hsize_t rows, hsize_t cols, double fill,
                                 hsize_t chunk_rows = 0);
  H5Dataset create_fixed_dataset(const std::string& name, hsize_t rows, hsize_t cols, std::int64_t fill,
                                 hsize_t chunk_rows = 0);
  /// The same for `rows` fixed-length strings of `width` bytes (null padded, UTF-8), filled with "".
  H5Dataset create_fixed_strings(const std::string& name, hsize_t rows, std::size_t width,
                                 hsize_t chunk_rows = 0);
  H5Dataset open_dataset(const std::string& name) const;
  H5Array<double> read_doubles(const std::string& name) const { return open_dataset(name).read_doubles(); }
  H5Array<std::int64_t> read_ints(const std::string& name) const { return open_dataset(name).read_ints(); }

private:
  friend class H5File;
  using H5Object::H5Object;
};

/// An open HDF5 file.
class H5File {
public:
  enum class Create {
    kFailIfExists, ///< error if the file exists
    kTruncate,     ///< replace an existing file
  };
  enum class Access { kReadOnly, kReadWrite };

  static H5File create(const std::string& path, Create mode = Create::kFailIfExists);
  /// Opens an existing file; one that cannot be opened (missing, not HDF5, cut short, a damaged
  /// superblock) throws InputError (H5DamageError when damaged): a file read is the user's input.
  static H5File open(const std::string& path, Access access = Access::kReadOnly);

  H5File(H5File&&) noexcept = default;
  H5File& operator=(H5File&&) noexcept = default;
  ~H5File() = default; ///< closes without reporting errors; call close() to see them

  const std::string& path() const { return path_; }
  /// True when the file's metadata carries checksums (superblock version 2 or later: the 1.10
  /// format bipedmc writes); false for a file of the earliest format, which cannot be checked
  /// for damage.
  bool checksummed() const;
  /// The one-line note a reader prints for a file that cannot be checked for damage ("" when it
  /// can): "note: <path> is of the earliest HDF5 format (written before bipedmc checksummed its
  /// files): it cannot be checked for damage".
  std::string damage_note() const;
  /// The root group "/"; open groups and datasets keep the file alive until closed.
  H5Group root() const;
  /// Writes all buffered data of the file to disk (H5Fflush, global scope).
  void flush();
  /// Closes the file.  Throws if it fails or if groups, datasets or attributes opened
  /// from it are still open (the file would then stay open and incomplete on disk).
  void close();

private:
  H5File(H5Id id, std::string path) : id_(std::move(id)), path_(std::move(path)) {}

  H5Id id_;
  std::string path_;
};

} // namespace bipedmc
