// Small RAII and error helpers over the HDF5 C API, shared by the H5MD reader/writer and the
// results sink. Debian's libhdf5 is not built thread-safe, so every HDF5 call in the process
// must hold hdf5_lock().
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "granpipe/dtype.hpp"

namespace granpipe::io {

/// The process-wide lock around the (non-thread-safe) HDF5 library.
std::unique_lock<std::recursive_mutex> hdf5_lock();

/// Owns one HDF5 identifier and closes it with the right H5*close.
class H5Id {
 public:
  H5Id() = default;
  explicit H5Id(hid_t id) : id_(id) {}
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  H5Id(H5Id&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  H5Id& operator=(H5Id&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~H5Id() { reset(); }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

/// The innermost messages of the current HDF5 error stack, for exception texts.
std::string hdf5_error_text();

/// Silences HDF5's own printing of error stacks (we report through exceptions instead).
void hdf5_quiet();

/// Native HDF5 type of a granpipe dtype.
hid_t h5_native_type(DType t);
/// granpipe dtype of a stored HDF5 type; false when it has no granpipe equivalent.
bool dtype_from_h5(hid_t type, DType& out);

bool h5_exists(hid_t loc, const std::string& path);

/// Writes small attributes; strings are stored as fixed-length ASCII, as H5MD asks (h5py
/// reads them as numpy bytes).
void write_attr_string(hid_t obj, const std::string& name, const std::string& value);
/// A variable-length ASCII string attribute, which h5py reads as str: MDAnalysis looks H5MD
/// `unit` strings up in a dict of str and misses a fixed-length one.
void write_attr_vlen_string(hid_t obj, const std::string& name, const std::string& value);
void write_attr_ints(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v);
void write_attr_double(hid_t obj, const std::string& name, double v);
std::string read_attr_string(hid_t obj, const std::string& name);  // "" when absent
std::vector<std::int64_t> read_attr_ints(hid_t obj, const std::string& name);

/// Creates every missing group on the path (like mkdir -p); returns the last one.
H5Id ensure_group(hid_t loc, const std::string& path);

/// Writes a whole contiguous dataset of `dims` (row-major) in one call.
void write_dataset(hid_t loc, const std::string& name, DType t, const std::vector<hsize_t>& dims,
                   const void* data);
/// Writes a string dataset (scalar, fixed-length).
void write_string_dataset(hid_t loc, const std::string& name, const std::string& value);
/// A 1-D dataset of variable-length UTF-8 strings (h5py reads it as an array of bytes).
void write_string_array(hid_t loc, const std::string& name, const std::vector<std::string>& values);

}  // namespace granpipe::io
