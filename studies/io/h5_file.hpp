#pragma once
/// @file h5_file.hpp
/// @brief A small RAII layer over the HDF5 C API: handles that always close, errors that
/// throw (naming the file and the object), an atomic Writer and a read-only Reader.
///
/// Paths are HDF5 object paths such as "/load_history/tip_position"; a missing leading
/// slash means the same thing. Every dataset carries a string attribute `units`.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace cisim::h5 {

/// A failed HDF5 operation; the message names the file and the object path.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Owns one HDF5 identifier of any kind (file, group, dataset, dataspace, attribute,
/// property list, datatype) and closes it with the matching H5?close call. Move-only.
class Handle {
 public:
  Handle() = default;
  /// Takes ownership of `id` (a negative id gives an empty handle).
  explicit Handle(hid_t id) noexcept : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& other) noexcept;
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  /// The identifier, still owned by this handle.
  hid_t get() const noexcept { return id_; }
  /// Whether the handle owns a (non-negative) identifier.
  bool valid() const noexcept { return id_ >= 0; }
  /// Closes the identifier now; errors while closing are ignored.
  void reset() noexcept;
  /// Closes the identifier and reports whether HDF5 accepted the close.
  bool close() noexcept;

 private:
  hid_t id_ = H5I_INVALID_HID;
};

/// Removes the temporary files `final_path + ".tmp-" + pid` of writers that are gone (killed
/// while writing: their process no longer exists); returns their paths. Writer::create calls it.
std::vector<std::string> remove_stale_temporaries(const std::string& final_path);

/// What a dataset made by Writer::create_rows holds.
enum class Element { f64, i32, i64, u64, text };

/// Writes one HDF5 file atomically: everything goes to `final_path + ".tmp-" + pid`,
/// and only commit() renames it onto the final path. Destroyed without commit(), the
/// temporary file is deleted, so a failed run never leaves a half-written output.
class Writer {
 public:
  /// Creates (truncating) the temporary file beside `final_path`; throws Error.
  static Writer create(const std::string& final_path);

  ~Writer();
  Writer(Writer&& other) noexcept;
  Writer& operator=(Writer&& other) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Writes a 1-D float64 dataset; `units` must be non-empty ("1" when dimensionless).
  void write(const std::string& dataset_path, const std::vector<double>& values,
             const std::string& units);
  /// Writes a 1-D int32 dataset.
  void write(const std::string& dataset_path, const std::vector<int>& values,
             const std::string& units);
  /// Writes a 1-D int64 dataset.
  void write(const std::string& dataset_path, const std::vector<std::int64_t>& values,
             const std::string& units);
  /// Writes a 1-D uint64 dataset.
  void write(const std::string& dataset_path, const std::vector<std::uint64_t>& values,
             const std::string& units);
  /// Writes a 1-D dataset of variable-length UTF-8 strings.
  void write(const std::string& dataset_path, const std::vector<std::string>& values,
             const std::string& units);
  /// Writes a rows x cols float64 dataset from row-major (C order) data.
  void write_matrix(const std::string& dataset_path, const double* row_major_data,
                    std::size_t rows, std::size_t cols, const std::string& units);

  /// Creates a rows x cols dataset of `element`s to be filled row block by row block with
  /// write_rows (cols = 0: a 1-D dataset of `rows`); chunked and compressed like the others, so
  /// that streaming data in never needs it all in memory.
  void create_rows(const std::string& dataset_path, std::size_t rows, std::size_t cols,
                   const std::string& units, Element element = Element::f64);
  /// Writes `count` rows starting at row `first` of a dataset made by create_rows, of the
  /// element type the data's type names.
  void write_rows(const std::string& dataset_path, std::size_t first, std::size_t count,
                  const double* row_major_data);
  void write_rows(const std::string& dataset_path, std::size_t first, std::size_t count,
                  const int* row_major_data);
  void write_rows(const std::string& dataset_path, std::size_t first, std::size_t count,
                  const std::int64_t* row_major_data);
  void write_rows(const std::string& dataset_path, std::size_t first, std::size_t count,
                  const std::uint64_t* row_major_data);
  void write_rows(const std::string& dataset_path, std::size_t first, std::size_t count,
                  const std::string* texts);

  /// Sets a variable-length UTF-8 string attribute (any size) on a group or dataset,
  /// creating the object as a group if it does not exist yet; replaces an existing one.
  void write_attribute(const std::string& object_path, const std::string& name,
                       const std::string& value);
  /// Sets a scalar float64 attribute.
  void write_attribute(const std::string& object_path, const std::string& name, double value);
  /// Sets a scalar int64 attribute.
  void write_attribute(const std::string& object_path, const std::string& name,
                       std::int64_t value);
  /// Sets a scalar int64 attribute (keeps a plain `int` argument from being ambiguous).
  void write_attribute(const std::string& object_path, const std::string& name, int value) {
    write_attribute(object_path, name, static_cast<std::int64_t>(value));
  }

  /// Flushes, closes and atomically renames the temporary file onto the final path.
  void commit();

  /// Where the file ends up after commit().
  const std::string& final_path() const { return final_path_; }
  /// The file being written until commit().
  const std::string& temp_path() const { return temp_path_; }

 private:
  Writer(std::string final_path, std::string temp_path, Handle file);
  /// Writes a block of rows of any memory type into an existing dataset.
  void write_rows_of(const std::string& dataset_path, std::size_t first, std::size_t count,
                     hid_t mem_type, const void* data);
  /// The open file id; throws if the writer was committed or moved from.
  hid_t file_id() const;
  /// Removes the temporary file unless committed; never throws.
  void discard() noexcept;

  std::string final_path_;
  std::string temp_path_;
  Handle file_;
  bool committed_ = false;
};

/// Reads an existing HDF5 file, read-only (for tests and tools).
class Reader {
 public:
  /// Opens `path`; throws Error naming the path when it cannot be opened.
  explicit Reader(const std::string& path);

  /// A dataset of any rank converted to float64 and flattened in C order.
  std::vector<double> read(const std::string& dataset_path) const;
  /// A dataset of any rank converted to int and flattened in C order.
  std::vector<int> read_int(const std::string& dataset_path) const;
  /// A dataset of any rank converted to int64 and flattened in C order.
  std::vector<std::int64_t> read_int64(const std::string& dataset_path) const;
  /// A dataset of any rank converted to uint64 and flattened in C order.
  std::vector<std::uint64_t> read_uint64(const std::string& dataset_path) const;
  /// A 1-D dataset of strings (variable-length).
  std::vector<std::string> read_strings(const std::string& dataset_path) const;
  /// The dataset's dimensions (empty for a scalar dataset).
  std::vector<std::size_t> shape(const std::string& dataset_path) const;
  /// A string attribute, variable- or fixed-length.
  std::string read_string_attribute(const std::string& object_path, const std::string& name) const;
  /// A numeric scalar attribute converted to float64.
  double read_double_attribute(const std::string& object_path, const std::string& name) const;
  /// A numeric scalar attribute converted to int64.
  std::int64_t read_int64_attribute(const std::string& object_path, const std::string& name) const;
  /// The absolute paths of every dataset in the file, sorted.
  std::vector<std::string> datasets() const;
  /// Whether a group or dataset exists at `path` (every component is checked).
  bool exists(const std::string& path) const;
  /// Whether the object exists and carries the attribute `name`.
  bool has_attribute(const std::string& object_path, const std::string& name) const;

  /// The file this reader opened.
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  Handle file_;
};

}  // namespace cisim::h5
