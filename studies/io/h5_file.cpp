/// @file h5_file.cpp
/// @brief RAII handles, error translation, and the Writer/Reader over the HDF5 C API.

#include "studies/io/h5_file.hpp"

#include <fmt/format.h>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <utility>

namespace cisim::h5 {
namespace {

/// Datasets up to this many elements stay contiguous: chunk indexing would cost more than
/// compression saves.
constexpr hsize_t kCompressAbove = 256;
/// Elements per chunk (64 KiB of float64), a common sweet spot for deflate.
constexpr hsize_t kChunkElements = 8192;
constexpr unsigned kDeflateLevel = 4;

/// Turns off HDF5's automatic error printing for the calling thread.
void silence_errors() noexcept {
  // The thread-safe build keeps the error stack, and its auto-print setting, per thread.
  thread_local bool silenced = false;
  if (!silenced) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    silenced = true;
  }
}

/// H5Ewalk2 callback keeping the description of the innermost (first-pushed) error.
herr_t keep_innermost(unsigned n, const H5E_error2_t* err, void* out) {
  if (n == 0 && err->desc != nullptr) *static_cast<std::string*>(out) = err->desc;
  return 0;
}

/// The innermost message on this thread's HDF5 error stack, which is then cleared.
std::string take_hdf5_detail() {
  std::string detail;
  // Walking upward starts at the innermost frame, where the cause is described.
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &detail);
  H5Eclear2(H5E_DEFAULT);
  return detail;
}

/// Where an operation happens, for error messages.
struct Site {
  const std::string& file;
  std::string object;  ///< already quoted ("'/a/b'", "attribute 'x' of '/a'"); empty for the file
};

/// Site naming an object (group or dataset) of a file.
Site object_site(const std::string& file_path, const std::string& object) {
  return Site{file_path, fmt::format("'{}'", object)};
}

/// Site naming an attribute of an object.
Site attribute_site(const std::string& file_path, const std::string& object, const std::string& name) {
  return Site{file_path, fmt::format("attribute '{}' of '{}'", name, object)};
}

/// Throws Error describing `what` failed at `site`, with HDF5's own reason appended.
[[noreturn]] void fail(const Site& site, const std::string& what) {
  std::string message = site.object.empty()
                            ? fmt::format("HDF5: {} '{}'", what, site.file)
                            : fmt::format("HDF5: {} {} in file '{}'", what, site.object, site.file);
  const std::string detail = take_hdf5_detail();
  if (!detail.empty()) message += ": " + detail;
  throw Error(message);
}

/// Wraps a freshly returned identifier, throwing when HDF5 signalled failure.
Handle take(hid_t id, const Site& site, const std::string& what) {
  if (id < 0) fail(site, what);
  return Handle(id);
}

/// Throws when an HDF5 status is negative.
void ok(herr_t status, const Site& site, const std::string& what) {
  if (status < 0) fail(site, what);
}

/// Splits "/a/b//c" into {"a", "b", "c"}.
std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    if (end > start) parts.push_back(path.substr(start, end - start));
    start = end + 1;
  }
  return parts;
}

/// The absolute path made of the first `count` components ("/" for none).
std::string join_path(const std::vector<std::string>& parts, std::size_t count) {
  if (count == 0) return "/";
  std::string out;
  for (std::size_t i = 0; i < count; ++i) out += "/" + parts[i];
  return out;
}

/// The canonical absolute form of an object path.
std::string normalise(const std::string& path) {
  const auto parts = split_path(path);
  return join_path(parts, parts.size());
}

/// Whether every component of the absolute path exists as a link.
bool path_exists(hid_t file, const std::string& path) {
  const auto parts = split_path(path);
  for (std::size_t i = 1; i <= parts.size(); ++i) {
    // Checking each prefix avoids H5Lexists failing on a missing intermediate group.
    if (H5Lexists(file, join_path(parts, i).c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  return true;
}

/// Whether the existing object at `path` is a group.
bool is_group(hid_t file, const std::string& path) {
  Handle object(H5Oopen(file, path.c_str(), H5P_DEFAULT));
  return object.valid() && H5Iget_type(object.get()) == H5I_GROUP;
}

/// Creates each missing group along the absolute path.
void ensure_groups(hid_t file, const std::string& file_path, const std::string& path) {
  const auto parts = split_path(path);
  for (std::size_t i = 1; i <= parts.size(); ++i) {
    const std::string prefix = join_path(parts, i);
    const Site site = object_site(file_path, prefix);
    const htri_t there = H5Lexists(file, prefix.c_str(), H5P_DEFAULT);
    ok(there, site, "cannot look up");
    if (there == 0) {
      take(H5Gcreate2(file, prefix.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), site,
           "cannot create group");
    } else if (!is_group(file, prefix)) {
      // HDF5's own message for a dataset in the way ("message type not found") is cryptic.
      fail(site, "cannot create objects below non-group");
    }
  }
}

/// The parent of an absolute path ("/a/b" -> "/a").
std::string parent_of(const std::string& path) {
  const auto parts = split_path(path);
  return join_path(parts, parts.empty() ? 0 : parts.size() - 1);
}

/// A variable-length UTF-8 string type: stored out of the object header, so any size fits.
Handle vlen_string_type(const Site& site) {
  Handle type = take(H5Tcopy(H5T_C_S1), site, "cannot create string type for");
  ok(H5Tset_size(type.get(), H5T_VARIABLE), site, "cannot create string type for");
  ok(H5Tset_cset(type.get(), H5T_CSET_UTF8), site, "cannot create string type for");
  return type;
}

/// Removes attribute `name` from `object` if present, so it can be written afresh.
void drop_attribute(hid_t object, const std::string& name, const Site& site) {
  const htri_t there = H5Aexists(object, name.c_str());
  ok(there, site, "cannot look up");
  if (there > 0) ok(H5Adelete(object, name.c_str()), site, "cannot replace");
}

/// Writes a scalar string attribute on an open object.
void put_string_attribute(hid_t object, const std::string& name, const std::string& value,
                          const Site& site) {
  drop_attribute(object, name, site);
  Handle type = vlen_string_type(site);
  Handle space = take(H5Screate(H5S_SCALAR), site, "cannot create dataspace for");
  Handle attr = take(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                     site, "cannot create");
  const char* text = value.c_str();
  ok(H5Awrite(attr.get(), type.get(), &text), site, "cannot write");
}

/// Writes a scalar numeric attribute on an open object.
void put_scalar_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t mem_type,
                          const void* value, const Site& site) {
  drop_attribute(object, name, site);
  Handle space = take(H5Screate(H5S_SCALAR), site, "cannot create dataspace for");
  Handle attr = take(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                     site, "cannot create");
  ok(H5Awrite(attr.get(), mem_type, value), site, "cannot write");
}

/// Product of the dimensions.
hsize_t element_count(const std::vector<hsize_t>& dims) {
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  return n;
}

/// Chunk dimensions of about kChunkElements, filled from the fastest-varying (last) axis.
std::vector<hsize_t> chunk_dims(const std::vector<hsize_t>& dims) {
  std::vector<hsize_t> chunk(dims.size(), 1);
  hsize_t budget = kChunkElements;
  for (std::size_t i = dims.size(); i-- > 0;) {
    chunk[i] = std::max<hsize_t>(1, std::min(dims[i], budget));
    budget = std::max<hsize_t>(1, budget / chunk[i]);
  }
  return chunk;
}

/// Creation properties: chunked + shuffle + deflate for large datasets, default otherwise.
Handle dataset_properties(const std::vector<hsize_t>& dims, const Site& site) {
  Handle dcpl = take(H5Pcreate(H5P_DATASET_CREATE), site, "cannot create properties for");
  if (element_count(dims) > kCompressAbove) {
    const auto chunk = chunk_dims(dims);
    ok(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), site,
       "cannot set chunking for");
    // Shuffling bytes first groups the similar exponent bytes of floats, helping deflate.
    ok(H5Pset_shuffle(dcpl.get()), site, "cannot set shuffle filter for");
    ok(H5Pset_deflate(dcpl.get(), kDeflateLevel), site, "cannot set deflate filter for");
  }
  return dcpl;
}

/// Creates and fills a dataset (with its `units` attribute), creating parent groups.
void create_dataset(hid_t file, const std::string& file_path, const std::string& dataset_path,
                    hid_t file_type, hid_t mem_type, const void* data,
                    const std::vector<hsize_t>& dims, const std::string& units) {
  const std::string path = normalise(dataset_path);
  const Site site = object_site(file_path, path);
  if (path == "/") fail(site, "a dataset needs a name, not");
  if (units.empty()) fail(site, "empty units (use \"1\" when dimensionless) for dataset");
  ensure_groups(file, file_path, parent_of(path));
  Handle space = take(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), site,
                      "cannot create dataspace for");
  Handle dcpl = dataset_properties(dims, site);
  Handle dataset = take(H5Dcreate2(file, path.c_str(), file_type, space.get(), H5P_DEFAULT,
                                   dcpl.get(), H5P_DEFAULT),
                        site, "cannot create dataset");
  // H5Dwrite refuses a null buffer, which an empty std::vector may hand out; a null `data`
  // leaves the dataset to be filled later (create_rows).
  if (element_count(dims) > 0 && data != nullptr) {
    ok(H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), site,
       "cannot write dataset");
  }
  put_string_attribute(dataset.get(), "units", units, attribute_site(file_path, path, "units"));
}

/// Makes sure a file's bytes are on disk before the rename publishes it.
void sync_to_disk(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    const std::string reason = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw Error(fmt::format("HDF5: cannot sync file '{}' to disk: {}", path, reason));
  }
  ::close(fd);
}

/// Opens an existing object (group or dataset) of a file.
Handle open_object(hid_t file, const std::string& file_path, const std::string& path) {
  return take(H5Oopen(file, path.c_str(), H5P_DEFAULT), object_site(file_path, path), "cannot open object");
}

/// Opens an existing dataset of a file.
Handle open_dataset(hid_t file, const std::string& file_path, const std::string& path) {
  return take(H5Dopen2(file, path.c_str(), H5P_DEFAULT), object_site(file_path, path),
              "cannot open dataset");
}

/// Reads a whole dataset converted to the memory type `mem_type` of T.
template <typename T>
std::vector<T> read_all(hid_t file, const std::string& file_path, const std::string& dataset_path,
                        hid_t mem_type) {
  silence_errors();
  const std::string path = normalise(dataset_path);
  const Site site = object_site(file_path, path);
  Handle dataset = open_dataset(file, file_path, path);
  Handle space = take(H5Dget_space(dataset.get()), site, "cannot get dataspace of");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail(site, "cannot count elements of");
  std::vector<T> out(static_cast<std::size_t>(n));
  if (n > 0) {
    ok(H5Dread(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), site,
       "cannot read dataset");
  }
  return out;
}

/// Opens an attribute holding exactly one value, checking its type class.
Handle open_single_attribute(hid_t file, const std::string& file_path, const std::string& object,
                             const std::string& name, bool want_string) {
  const Site site = attribute_site(file_path, object, name);
  Handle attr = take(H5Aopen_by_name(file, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT),
                     site, "cannot open");
  Handle space = take(H5Aget_space(attr.get()), site, "cannot get dataspace of");
  if (H5Sget_simple_extent_npoints(space.get()) != 1) fail(site, "expected a single value in");
  Handle type = take(H5Aget_type(attr.get()), site, "cannot get type of");
  const H5T_class_t cls = H5Tget_class(type.get());
  const bool is_string = cls == H5T_STRING;
  const bool is_number = cls == H5T_INTEGER || cls == H5T_FLOAT;
  if (want_string ? !is_string : !is_number) {
    fail(site, want_string ? "expected a string in" : "expected a number in");
  }
  return attr;
}

/// Reads a numeric scalar attribute converted to the memory type of T.
template <typename T>
T read_scalar_attribute(hid_t file, const std::string& file_path, const std::string& object_path,
                        const std::string& name, hid_t mem_type) {
  silence_errors();
  const std::string object = normalise(object_path);
  Handle attr = open_single_attribute(file, file_path, object, name, false);
  T value{};
  ok(H5Aread(attr.get(), mem_type, &value), attribute_site(file_path, object, name),
     "cannot read");
  return value;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Handle

Handle::Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = std::exchange(other.id_, H5I_INVALID_HID);
  }
  return *this;
}

void Handle::reset() noexcept {
  if (!close()) H5Eclear2(H5E_DEFAULT);
}

bool Handle::close() noexcept {
  if (id_ < 0) return true;
  silence_errors();
  const hid_t id = std::exchange(id_, H5I_INVALID_HID);
  // Each kind of identifier has its own close call; H5Idec_ref covers anything else.
  switch (H5Iget_type(id)) {
    case H5I_FILE: return H5Fclose(id) >= 0;
    case H5I_GROUP: return H5Gclose(id) >= 0;
    case H5I_DATASET: return H5Dclose(id) >= 0;
    case H5I_DATASPACE: return H5Sclose(id) >= 0;
    case H5I_ATTR: return H5Aclose(id) >= 0;
    case H5I_GENPROP_LST: return H5Pclose(id) >= 0;
    case H5I_DATATYPE: return H5Tclose(id) >= 0;
    case H5I_BADID: return false;
    default: return H5Idec_ref(id) >= 0;
  }
}

// ---------------------------------------------------------------------------------------------
// Writer

Writer::Writer(std::string final_path, std::string temp_path, Handle file)
    : final_path_(std::move(final_path)), temp_path_(std::move(temp_path)), file_(std::move(file)) {}

std::vector<std::string> remove_stale_temporaries(const std::string& final_path) {
  namespace fs = std::filesystem;
  std::vector<std::string> removed;
  const fs::path final_file(final_path);
  const fs::path dir = final_file.parent_path().empty() ? fs::path(".") : final_file.parent_path();
  const std::string prefix = final_file.filename().string() + ".tmp-";
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    const pid_t pid = static_cast<pid_t>(std::stol(digits));
    // Only a writer that is gone: a live one (another rank, another command) keeps its file.
    if (pid <= 0 || pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
    std::error_code ignored;
    if (fs::remove(it->path(), ignored)) removed.push_back(it->path().string());
  }
  return removed;
}

Writer Writer::create(const std::string& final_path) {
  silence_errors();
  remove_stale_temporaries(final_path);
  std::string temp_path = final_path + ".tmp-" + std::to_string(::getpid());
  Handle file = take(H5Fcreate(temp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
                     Site{temp_path, ""}, "cannot create temporary file");
  return Writer(final_path, std::move(temp_path), std::move(file));
}

Writer::~Writer() { discard(); }

Writer::Writer(Writer&& other) noexcept
    : final_path_(std::exchange(other.final_path_, {})),
      temp_path_(std::exchange(other.temp_path_, {})),
      file_(std::move(other.file_)),
      committed_(std::exchange(other.committed_, false)) {}

Writer& Writer::operator=(Writer&& other) noexcept {
  if (this != &other) {
    discard();
    final_path_ = std::exchange(other.final_path_, {});
    temp_path_ = std::exchange(other.temp_path_, {});
    file_ = std::move(other.file_);
    committed_ = std::exchange(other.committed_, false);
  }
  return *this;
}

void Writer::discard() noexcept {
  file_.reset();
  if (!committed_ && !temp_path_.empty()) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
  temp_path_.clear();
}

hid_t Writer::file_id() const {
  if (!file_.valid()) {
    throw Error(fmt::format("HDF5: writer for '{}' is already committed or moved from", final_path_));
  }
  silence_errors();
  return file_.get();
}

void Writer::write(const std::string& path, const std::vector<double>& values, const std::string& units) {
  create_dataset(file_id(), temp_path_, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), {values.size()}, units);
}

void Writer::write(const std::string& path, const std::vector<int>& values, const std::string& units) {
  create_dataset(file_id(), temp_path_, path, H5T_STD_I32LE, H5T_NATIVE_INT, values.data(), {values.size()}, units);
}

void Writer::write(const std::string& path, const std::vector<std::int64_t>& values, const std::string& units) {
  create_dataset(file_id(), temp_path_, path, H5T_STD_I64LE, H5T_NATIVE_INT64, values.data(), {values.size()}, units);
}

void Writer::write(const std::string& path, const std::vector<std::uint64_t>& values, const std::string& units) {
  create_dataset(file_id(), temp_path_, path, H5T_STD_U64LE, H5T_NATIVE_UINT64, values.data(), {values.size()}, units);
}

void Writer::write(const std::string& path, const std::vector<std::string>& values, const std::string& units) {
  create_rows(path, values.size(), 0, units, Element::text);
  write_rows(path, 0, values.size(), values.data());
}

void Writer::create_rows(const std::string& dataset_path, std::size_t rows, std::size_t cols,
                         const std::string& units, Element element) {
  std::vector<hsize_t> dims{static_cast<hsize_t>(rows)};
  if (cols > 0) dims.push_back(static_cast<hsize_t>(cols));
  if (element == Element::text) {
    Handle type = vlen_string_type(object_site(temp_path_, normalise(dataset_path)));
    create_dataset(file_id(), temp_path_, dataset_path, type.get(), type.get(), nullptr, dims, units);
    return;
  }
  const hid_t file_type[] = {H5T_IEEE_F64LE, H5T_STD_I32LE, H5T_STD_I64LE, H5T_STD_U64LE};
  const hid_t mem_type[] = {H5T_NATIVE_DOUBLE, H5T_NATIVE_INT, H5T_NATIVE_INT64, H5T_NATIVE_UINT64};
  const auto e = static_cast<std::size_t>(element);
  create_dataset(file_id(), temp_path_, dataset_path, file_type[e], mem_type[e], nullptr, dims, units);
}

void Writer::write_rows_of(const std::string& dataset_path, std::size_t first, std::size_t count,
                           hid_t mem_type, const void* data) {
  if (count == 0) return;
  const hid_t file = file_id();
  const std::string path = normalise(dataset_path);
  const Site site = object_site(temp_path_, path);
  Handle dataset = open_dataset(file, temp_path_, path);
  Handle file_space = take(H5Dget_space(dataset.get()), site, "cannot get dataspace of");
  const int rank = H5Sget_simple_extent_ndims(file_space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 1)), 1);
  ok(H5Sget_simple_extent_dims(file_space.get(), dims.data(), nullptr), site, "cannot get dimensions of");
  std::vector<hsize_t> start(dims.size(), 0), block = dims;
  start[0] = static_cast<hsize_t>(first);
  block[0] = static_cast<hsize_t>(count);
  if (start[0] + block[0] > dims[0]) fail(site, fmt::format("rows {}..{} lie outside", first, first + count));
  ok(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, block.data(), nullptr),
     site, "cannot select rows of");
  Handle mem_space = take(H5Screate_simple(static_cast<int>(block.size()), block.data(), nullptr), site,
                          "cannot create dataspace for");
  ok(H5Dwrite(dataset.get(), mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data), site,
     "cannot write rows of");
}

void Writer::write_rows(const std::string& path, std::size_t first, std::size_t count, const double* data) {
  write_rows_of(path, first, count, H5T_NATIVE_DOUBLE, data);
}

void Writer::write_rows(const std::string& path, std::size_t first, std::size_t count, const int* data) {
  write_rows_of(path, first, count, H5T_NATIVE_INT, data);
}

void Writer::write_rows(const std::string& path, std::size_t first, std::size_t count, const std::int64_t* data) {
  write_rows_of(path, first, count, H5T_NATIVE_INT64, data);
}

void Writer::write_rows(const std::string& path, std::size_t first, std::size_t count, const std::uint64_t* data) {
  write_rows_of(path, first, count, H5T_NATIVE_UINT64, data);
}

void Writer::write_rows(const std::string& dataset_path, std::size_t first, std::size_t count,
                        const std::string* texts) {
  std::vector<const char*> pointers(count);
  for (std::size_t i = 0; i < count; ++i) pointers[i] = texts[i].c_str();
  Handle type = vlen_string_type(object_site(temp_path_, normalise(dataset_path)));
  write_rows_of(dataset_path, first, count, type.get(), pointers.data());
}

void Writer::write_matrix(const std::string& dataset_path, const double* row_major_data,
                          std::size_t rows, std::size_t cols, const std::string& units) {
  create_dataset(file_id(), temp_path_, dataset_path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                 row_major_data, {static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)}, units);
}

void Writer::write_attribute(const std::string& object_path, const std::string& name,
                             const std::string& value) {
  const hid_t file = file_id();
  const std::string object = normalise(object_path);
  if (!path_exists(file, object)) ensure_groups(file, temp_path_, object);
  Handle target = open_object(file, temp_path_, object);
  put_string_attribute(target.get(), name, value, attribute_site(temp_path_, object, name));
}

void Writer::write_attribute(const std::string& object_path, const std::string& name, double value) {
  const hid_t file = file_id();
  const std::string object = normalise(object_path);
  if (!path_exists(file, object)) ensure_groups(file, temp_path_, object);
  Handle target = open_object(file, temp_path_, object);
  put_scalar_attribute(target.get(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value,
                       attribute_site(temp_path_, object, name));
}

void Writer::write_attribute(const std::string& object_path, const std::string& name,
                             std::int64_t value) {
  const hid_t file = file_id();
  const std::string object = normalise(object_path);
  if (!path_exists(file, object)) ensure_groups(file, temp_path_, object);
  Handle target = open_object(file, temp_path_, object);
  put_scalar_attribute(target.get(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value,
                       attribute_site(temp_path_, object, name));
}

void Writer::commit() {
  const Site site{temp_path_, ""};
  ok(H5Fflush(file_id(), H5F_SCOPE_GLOBAL), site, "cannot flush file");
  if (!file_.close()) fail(site, "cannot close file");
  sync_to_disk(temp_path_);
  // rename(2) replaces the final path atomically: readers see the old file or the new one.
  std::error_code ec;
  std::filesystem::rename(temp_path_, final_path_, ec);
  if (ec) {
    throw Error(fmt::format("HDF5: cannot rename '{}' onto '{}': {}", temp_path_, final_path_,
                            ec.message()));
  }
  committed_ = true;
}

// ---------------------------------------------------------------------------------------------
// Reader

Reader::Reader(const std::string& path) : path_(path) {
  silence_errors();
  file_ = take(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), Site{path_, ""},
               "cannot open file");
}

std::vector<double> Reader::read(const std::string& dataset_path) const {
  return read_all<double>(file_.get(), path_, dataset_path, H5T_NATIVE_DOUBLE);
}

std::vector<int> Reader::read_int(const std::string& dataset_path) const {
  return read_all<int>(file_.get(), path_, dataset_path, H5T_NATIVE_INT);
}

std::vector<std::int64_t> Reader::read_int64(const std::string& dataset_path) const {
  return read_all<std::int64_t>(file_.get(), path_, dataset_path, H5T_NATIVE_INT64);
}

std::vector<std::uint64_t> Reader::read_uint64(const std::string& dataset_path) const {
  return read_all<std::uint64_t>(file_.get(), path_, dataset_path, H5T_NATIVE_UINT64);
}

std::vector<std::string> Reader::read_strings(const std::string& dataset_path) const {
  silence_errors();
  const std::string path = normalise(dataset_path);
  const Site site = object_site(path_, path);
  Handle dataset = open_dataset(file_.get(), path_, path);
  Handle space = take(H5Dget_space(dataset.get()), site, "cannot get dataspace of");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail(site, "cannot count elements of");
  Handle type = vlen_string_type(site);
  std::vector<char*> pointers(static_cast<std::size_t>(n), nullptr);
  if (n > 0) {
    ok(H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()), site,
       "cannot read dataset");
  }
  std::vector<std::string> out;
  out.reserve(pointers.size());
  for (char* p : pointers) out.emplace_back(p != nullptr ? p : "");
  if (n > 0) H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, pointers.data());
  return out;
}

std::vector<std::size_t> Reader::shape(const std::string& dataset_path) const {
  silence_errors();
  const std::string path = normalise(dataset_path);
  const Site site = object_site(path_, path);
  Handle dataset = open_dataset(file_.get(), path_, path);
  Handle space = take(H5Dget_space(dataset.get()), site, "cannot get dataspace of");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail(site, "cannot get rank of");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) ok(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), site,
                   "cannot get dimensions of");
  return std::vector<std::size_t>(dims.begin(), dims.end());
}

std::string Reader::read_string_attribute(const std::string& object_path,
                                          const std::string& name) const {
  silence_errors();
  const std::string object = normalise(object_path);
  const Site site = attribute_site(path_, object, name);
  Handle attr = open_single_attribute(file_.get(), path_, object, name, true);
  Handle file_type = take(H5Aget_type(attr.get()), site, "cannot get type of");
  Handle mem_type = take(H5Tcopy(H5T_C_S1), site, "cannot create string type for");
  // HDF5 does not convert between character sets, so read in the stored one.
  ok(H5Tset_cset(mem_type.get(), H5Tget_cset(file_type.get())), site, "cannot set charset for");

  if (H5Tis_variable_str(file_type.get()) > 0) {
    ok(H5Tset_size(mem_type.get(), H5T_VARIABLE), site, "cannot create string type for");
    char* text = nullptr;
    ok(H5Aread(attr.get(), mem_type.get(), &text), site, "cannot read");
    std::string value = text != nullptr ? text : "";
    Handle space = take(H5Aget_space(attr.get()), site, "cannot get dataspace of");
    H5Dvlen_reclaim(mem_type.get(), space.get(), H5P_DEFAULT, &text);
    return value;
  }
  const std::size_t size = H5Tget_size(file_type.get());
  // One spare byte so a null-terminated memory string keeps every stored character.
  ok(H5Tset_size(mem_type.get(), size + 1), site, "cannot create string type for");
  std::string buffer(size + 1, '\0');
  ok(H5Aread(attr.get(), mem_type.get(), buffer.data()), site, "cannot read");
  buffer.resize(std::strlen(buffer.c_str()));
  return buffer;
}

double Reader::read_double_attribute(const std::string& object_path, const std::string& name) const {
  return read_scalar_attribute<double>(file_.get(), path_, object_path, name, H5T_NATIVE_DOUBLE);
}

std::int64_t Reader::read_int64_attribute(const std::string& object_path,
                                          const std::string& name) const {
  return read_scalar_attribute<std::int64_t>(file_.get(), path_, object_path, name,
                                             H5T_NATIVE_INT64);
}

namespace {
/// H5Ovisit callback collecting dataset paths.
herr_t collect_dataset(hid_t, const char* name, const H5O_info_t* info, void* out) {
  if (info->type == H5O_TYPE_DATASET) static_cast<std::vector<std::string>*>(out)->push_back(std::string("/") + name);
  return 0;
}
}  // namespace

std::vector<std::string> Reader::datasets() const {
  silence_errors();
  std::vector<std::string> out;
  ok(H5Ovisit(file_.get(), H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &out), Site{path_, ""},
     "cannot list the datasets of");
  std::sort(out.begin(), out.end());
  return out;
}

bool Reader::exists(const std::string& path) const {
  silence_errors();
  return path_exists(file_.get(), normalise(path));
}

bool Reader::has_attribute(const std::string& object_path, const std::string& name) const {
  silence_errors();
  const std::string object = normalise(object_path);
  if (!path_exists(file_.get(), object)) return false;
  const htri_t there = H5Aexists_by_name(file_.get(), object.c_str(), name.c_str(), H5P_DEFAULT);
  if (there < 0) H5Eclear2(H5E_DEFAULT);
  return there > 0;
}

}  // namespace cisim::h5
