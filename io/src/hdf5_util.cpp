#include "granpipe_io/hdf5_util.hpp"

#include <cstring>

#include "granpipe/error.hpp"

namespace granpipe::io {

std::unique_lock<std::recursive_mutex> hdf5_lock() {
  static std::recursive_mutex m;
  return std::unique_lock<std::recursive_mutex>(m);
}

void H5Id::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      break;
  }
  id_ = H5I_INVALID_HID;
}

namespace {
herr_t collect(unsigned n, const H5E_error2_t* e, void* out) {
  auto* s = static_cast<std::string*>(out);
  if (n < 2 && e->desc) *s += std::string(s->empty() ? "" : "; ") + e->desc;
  return 0;
}
}  // namespace

std::string hdf5_error_text() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect, &s);
  H5Eclear2(H5E_DEFAULT);
  return s.empty() ? "HDF5 error" : s;
}

void hdf5_quiet() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

hid_t h5_native_type(DType t) {
  switch (t) {
    case DType::kFloat64:
      return H5T_NATIVE_DOUBLE;
    case DType::kInt32:
      return H5T_NATIVE_INT32;
    case DType::kInt64:
      return H5T_NATIVE_INT64;
    case DType::kUInt8:
      return H5T_NATIVE_UINT8;
  }
  throw InternalError("hdf5: unknown dtype");
}

bool dtype_from_h5(hid_t type, DType& out) {
  const H5T_class_t c = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  if (c == H5T_FLOAT) {
    out = DType::kFloat64;  // float32 files are widened on read
    return true;
  }
  if (c == H5T_INTEGER) {
    const bool is_signed = H5Tget_sign(type) == H5T_SGN_2;
    if (size == 1 && !is_signed)
      out = DType::kUInt8;
    else if (size <= 4)
      out = DType::kInt32;
    else
      out = DType::kInt64;
    return true;
  }
  return false;
}

bool h5_exists(hid_t loc, const std::string& path) {
  // H5Lexists fails on a missing intermediate group, so walk component by component.
  std::string prefix;
  size_t start = 0;
  while (start <= path.size()) {
    const size_t slash = path.find('/', start);
    const std::string part =
        path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
    if (!part.empty()) {
      prefix += (prefix.empty() ? "" : "/") + part;
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
  return true;
}

void write_attr_string(hid_t obj, const std::string& name, const std::string& value) {
  H5Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  H5Id space(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Id attr(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr, type, value.empty() ? "" : value.data()) < 0)
    throw Error("hdf5: cannot write attribute '" + name + "': " + hdf5_error_text());
}

void write_attr_vlen_string(hid_t obj, const std::string& name, const std::string& value) {
  H5Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, H5T_VARIABLE);
  H5Id space(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Id attr(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT));
  const char* p = value.c_str();
  if (!attr.valid() || H5Awrite(attr, type, &p) < 0)
    throw Error("hdf5: cannot write attribute '" + name + "': " + hdf5_error_text());
}

void write_attr_ints(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v) {
  hsize_t n = v.size();
  H5Id space(H5Screate_simple(1, &n, nullptr));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Id attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_INT32, space, H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr, H5T_NATIVE_INT32, v.data()) < 0)
    throw Error("hdf5: cannot write attribute '" + name + "': " + hdf5_error_text());
}

void write_attr_double(hid_t obj, const std::string& name, double v) {
  H5Id space(H5Screate(H5S_SCALAR));
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Id attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid() || H5Awrite(attr, H5T_NATIVE_DOUBLE, &v) < 0)
    throw Error("hdf5: cannot write attribute '" + name + "': " + hdf5_error_text());
}

std::string read_attr_string(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) return "";
  H5Id attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  H5Id ftype(H5Aget_type(attr));
  if (H5Tget_class(ftype) != H5T_STRING) return "";
  if (H5Tis_variable_str(ftype) > 0) {
    H5Id mtype(H5Tcopy(H5T_C_S1));
    H5Tset_size(mtype, H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(attr, mtype, &p) < 0 || !p) return "";
    std::string s(p);
    H5free_memory(p);
    return s;
  }
  // One more byte than stored: a NUL-terminated memory type keeps every stored character.
  std::vector<char> buf(H5Tget_size(ftype) + 1, '\0');
  H5Id mtype(H5Tcopy(H5T_C_S1));
  H5Tset_size(mtype, buf.size());
  if (H5Aread(attr, mtype, buf.data()) < 0) return "";
  return std::string(buf.data(), strnlen(buf.data(), buf.size()));
}

std::vector<std::int64_t> read_attr_ints(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) return {};
  H5Id attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  H5Id space(H5Aget_space(attr));
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<std::int64_t> v(n > 0 ? static_cast<size_t>(n) : 0);
  if (!v.empty() && H5Aread(attr, H5T_NATIVE_INT64, v.data()) < 0) return {};
  return v;
}

H5Id ensure_group(hid_t loc, const std::string& path) {
  std::string prefix;
  size_t start = 0;
  while (start < path.size()) {
    size_t slash = path.find('/', start);
    if (slash == std::string::npos) slash = path.size();
    const std::string part = path.substr(start, slash - start);
    if (!part.empty()) {
      prefix += (prefix.empty() ? "" : "/") + part;
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) {
        H5Id g(H5Gcreate2(loc, prefix.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
        if (!g.valid())
          throw Error("hdf5: cannot create group '" + prefix + "': " + hdf5_error_text());
      }
    }
    start = slash + 1;
  }
  H5Id g(H5Gopen2(loc, path.c_str(), H5P_DEFAULT));
  if (!g.valid()) throw Error("hdf5: cannot open group '" + path + "': " + hdf5_error_text());
  return g;
}

void write_dataset(hid_t loc, const std::string& name, DType t, const std::vector<hsize_t>& dims,
                   const void* data) {
  H5Id space(dims.empty() ? H5Screate(H5S_SCALAR)
                          : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  // No object timestamps: the same results give the same bytes.
  H5Pset_obj_track_times(dcpl, false);
  H5Id ds(H5Dcreate2(loc, name.c_str(), h5_native_type(t), space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
  if (!ds.valid()) throw Error("hdf5: cannot create dataset '" + name + "': " + hdf5_error_text());
  hsize_t n = 1;
  for (auto d : dims) n *= d;
  if (n > 0 && H5Dwrite(ds, h5_native_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw Error("hdf5: cannot write dataset '" + name + "': " + hdf5_error_text());
}

void write_string_dataset(hid_t loc, const std::string& name, const std::string& value) {
  H5Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, value.empty() ? 1 : value.size());
  H5Id space(H5Screate(H5S_SCALAR));
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(dcpl, false);
  H5Id ds(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
  if (!ds.valid() ||
      H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, value.empty() ? "" : value.data()) < 0)
    throw Error("hdf5: cannot write dataset '" + name + "': " + hdf5_error_text());
}

void write_string_array(hid_t loc, const std::string& name,
                        const std::vector<std::string>& values) {
  H5Id type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hsize_t n = values.size();
  H5Id space(H5Screate_simple(1, &n, nullptr));
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(dcpl, false);
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  H5Id ds(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
  if (!ds.valid() || (n && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0))
    throw Error("hdf5: cannot write dataset '" + name + "': " + hdf5_error_text());
}

}  // namespace granpipe::io
