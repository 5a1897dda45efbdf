// Internal: RAII handles over the HDF5 1.10 C API and the few operations the archive needs,
// each turning a failure into an ArchiveError that names the file, the object and HDF5's
// reasons (its error stack). Not part of the public API: only archive/*.cpp include it.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "archive/archive.hpp"

namespace granular::archive::h5 {

// Held by every public entry point: the serial HDF5 library must not be entered by two
// threads at once. Also turns HDF5's automatic error printing off for the calling thread
// (per-thread state in thread-safe builds), since errors become exceptions instead.
class Lock {
 public:
  Lock();

 private:
  std::lock_guard<std::recursive_mutex> guard_;
};

template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now and returns the status, for callers that must report a failed close (a file's
  // close is where its last data reach the disk).
  herr_t close() {
    const herr_t r = id_ >= 0 ? Close(id_) : 0;
    id_ = H5I_INVALID_HID;
    return r;
  }
  void reset() { (void)close(); }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Dataset = Handle<H5Dclose>;
using Space = Handle<H5Sclose>;
using Type = Handle<H5Tclose>;
using Plist = Handle<H5Pclose>;
using Attr = Handle<H5Aclose>;

// Native (memory) and little-endian file types of the element types the archive stores.
template <class T>
struct TypeOf;
template <>
struct TypeOf<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <>
struct TypeOf<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};
template <>
struct TypeOf<std::uint64_t> {
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
};
template <>
struct TypeOf<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <>
struct TypeOf<std::int8_t> {
  static hid_t mem() { return H5T_NATIVE_INT8; }
  static hid_t file() { return H5T_STD_I8LE; }
};
template <>
struct TypeOf<std::uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
};

// The file an operation is about, for the messages.
class Ctx {
 public:
  explicit Ctx(std::string path) : path_(std::move(path)) {}
  const std::string& path() const { return path_; }

  // "archive 'PATH': WHAT 'OBJECT': <HDF5 error stack>", then clears the stack.
  [[noreturn]] void fail(const std::string& what, const std::string& object) const;
  // A failure of ours (no HDF5 call failed): "archive 'PATH': MESSAGE".
  [[noreturn]] void refuse(const std::string& message) const;

  hid_t id(hid_t id, const char* what, const std::string& object) const {
    if (id < 0) fail(what, object);
    return id;
  }
  void ok(herr_t status, const char* what, const std::string& object) const {
    if (status < 0) fail(what, object);
  }

 private:
  std::string path_;
};

// --- objects --------------------------------------------------------------------------------
// Whether `path` (absolute, or relative to loc) names an object; false when any part is missing.
bool exists(const Ctx& ctx, hid_t loc, const std::string& path);
Group create_group(const Ctx& ctx, hid_t loc, const std::string& path);
Group open_group(const Ctx& ctx, hid_t loc, const std::string& path);
Dataset open_dataset(const Ctx& ctx, hid_t loc, const std::string& path);
void hard_link(const Ctx& ctx, hid_t file, const std::string& target, const std::string& link);
void unlink(const Ctx& ctx, hid_t loc, const std::string& path);

// --- attributes -----------------------------------------------------------------------------
bool has_attr(const Ctx& ctx, hid_t obj, const std::string& name);
void delete_attr(const Ctx& ctx, hid_t obj, const std::string& name);
// Variable-length UTF-8 string (h5py reads it as str).
void write_attr_string(const Ctx& ctx, hid_t obj, const std::string& name,
                       const std::string& value);
std::string read_attr_string(const Ctx& ctx, hid_t obj, const std::string& name);
// Fixed-length strings, rank 1 (H5MD's box `boundary` is such an array).
void write_attr_strings(const Ctx& ctx, hid_t obj, const std::string& name,
                        const std::vector<std::string>& values);

void write_attr_raw(const Ctx& ctx, hid_t obj, const std::string& name, hid_t file_type,
                    hid_t mem_type, const void* data, hsize_t count, bool scalar);
void read_attr_raw(const Ctx& ctx, hid_t obj, const std::string& name, hid_t mem_type, void* data,
                   hsize_t count);

template <class T>
void write_attr(const Ctx& ctx, hid_t obj, const std::string& name, T value) {
  write_attr_raw(ctx, obj, name, TypeOf<T>::file(), TypeOf<T>::mem(), &value, 1, true);
}
template <class T>
void write_attr_array(const Ctx& ctx, hid_t obj, const std::string& name,
                      const std::vector<T>& values) {
  write_attr_raw(ctx, obj, name, TypeOf<T>::file(), TypeOf<T>::mem(), values.data(), values.size(),
                 false);
}
template <class T>
T read_attr(const Ctx& ctx, hid_t obj, const std::string& name) {
  T value{};
  read_attr_raw(ctx, obj, name, TypeOf<T>::mem(), &value, 1);
  return value;
}

// --- datasets -------------------------------------------------------------------------------
// Scalar variable-length UTF-8 string dataset (texts of any length: a study file, a JSON
// document).
void write_string_dataset(const Ctx& ctx, hid_t loc, const std::string& path,
                          const std::string& value);
std::string read_string_dataset(const Ctx& ctx, hid_t loc, const std::string& path);

// A fixed-size, contiguous dataset of `dims`.
void write_fixed(const Ctx& ctx, hid_t loc, const std::string& path, hid_t file_type,
                 hid_t mem_type, const std::vector<hsize_t>& dims, const void* data);

// A dataset of shape [0, row...] growing along its first dimension without limit; chunked,
// shuffled and deflated. `chunk` has the dataset's rank.
Dataset create_extendable(const Ctx& ctx, hid_t loc, const std::string& path, hid_t file_type,
                          const std::vector<hsize_t>& row, const std::vector<hsize_t>& chunk);

// The dataset's shape.
std::vector<hsize_t> shape(const Ctx& ctx, hid_t dset, const std::string& path);
// Its first dimension; a scalar dataset is refused (ArchiveError).
inline hsize_t length(const Ctx& ctx, hid_t dset, const std::string& path) {
  const std::vector<hsize_t> s = shape(ctx, dset, path);
  if (s.empty()) ctx.refuse("dataset '" + path + "' is a scalar where a table is expected");
  return s[0];
}
void resize(const Ctx& ctx, hid_t dset, const std::string& path, hsize_t rows);

// Appends `rows` rows (each the dataset's trailing shape) from `data`.
void append_rows(const Ctx& ctx, hid_t dset, const std::string& path, hid_t mem_type, hsize_t rows,
                 const void* data);
// Reads rows [first, first + rows) into `data`, which holds values_per_row values a row; a
// dataset whose rows are of another size is refused (ArchiveError), never read past `data`.
void read_rows(const Ctx& ctx, hid_t dset, const std::string& path, hid_t mem_type, hsize_t first,
               hsize_t rows, hsize_t values_per_row, void* data);

template <class T>
std::vector<T> read_all(const Ctx& ctx, hid_t loc, const std::string& path) {
  Dataset d = open_dataset(ctx, loc, path);
  const std::vector<hsize_t> s = shape(ctx, d.get(), path);
  if (s.empty()) ctx.refuse("dataset '" + path + "' is a scalar where a table is expected");
  hsize_t n = 1;
  for (hsize_t x : s)
    n *= x;
  std::vector<T> out(n);
  if (n > 0) read_rows(ctx, d.get(), path, TypeOf<T>::mem(), 0, s.at(0), n / s.at(0), out.data());
  return out;
}

}  // namespace granular::archive::h5
