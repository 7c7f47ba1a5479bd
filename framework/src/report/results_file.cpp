#include "report/results_file.hpp"

#include <cstdio>

#include "granpipe/error.hpp"

namespace granpipe::report {

ResultsFile::ResultsFile(const std::filesystem::path& path) : path_(path) {
  auto lock = io::hdf5_lock();
  io::hdf5_quiet();
  file_ = io::H5Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file_.valid()) throw FileIOError(path.string(), "cannot open the results file");
  auto ints = [&](const char* name) {
    std::vector<std::int64_t> out;
    if (auto a = read(std::string("frames/") + name))
      for (double v : a->values) out.push_back(static_cast<std::int64_t>(v));
    return out;
  };
  positions_ = ints("position");
  steps_ = ints("step");
  if (auto t = read("frames/time")) times_ = t->values;
}

std::optional<Array> ResultsFile::read(const std::string& path) const {
  auto lock = io::hdf5_lock();
  if (!io::h5_exists(file_, path)) return std::nullopt;
  io::H5Id ds(H5Dopen2(file_, path.c_str(), H5P_DEFAULT));
  if (!ds.valid()) return std::nullopt;  // a group
  io::H5Id space(H5Dget_space(ds));
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  Array a;
  std::size_t n = 1;
  for (hsize_t d : dims) {
    a.shape.push_back(static_cast<std::size_t>(d));
    n *= static_cast<std::size_t>(d);
  }
  if (rank == 0) a.shape = {1};
  a.values.resize(n);
  io::H5Id type(H5Dget_type(ds));
  if (H5Tget_class(type) != H5T_INTEGER && H5Tget_class(type) != H5T_FLOAT &&
      H5Tget_class(type) != H5T_ENUM)
    return std::nullopt;  // strings: see text()
  if (n > 0 && H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.values.data()) < 0)
    throw FileIOError(path_.string(), path + ": " + io::hdf5_error_text());
  return a;
}

std::string ResultsFile::frame_group(const std::string& node, const std::string& output,
                                     std::int64_t position) {
  char frame[32];
  std::snprintf(frame, sizeof frame, "frame_%08lld", static_cast<long long>(position));
  return "nodes/" + node + "/" + output + "/" + frame;
}

std::optional<Array> ResultsFile::frame_column(const std::string& node, const std::string& output,
                                               std::int64_t position,
                                               const std::string& column) const {
  return read(frame_group(node, output, position) + "/" + column);
}

std::string ResultsFile::text(const std::string& path) const {
  auto lock = io::hdf5_lock();
  if (!io::h5_exists(file_, path)) return "";
  io::H5Id ds(H5Dopen2(file_, path.c_str(), H5P_DEFAULT));
  if (!ds.valid()) return "";
  io::H5Id type(H5Dget_type(ds));
  if (H5Tget_class(type) != H5T_STRING) return "";
  if (H5Tis_variable_str(type) > 0) {
    char* s = nullptr;
    io::H5Id mem(H5Tcopy(H5T_C_S1));
    H5Tset_size(mem, H5T_VARIABLE);
    if (H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, &s) < 0 || !s) return "";
    std::string out(s);
    H5free_memory(s);
    return out;
  }
  std::string out(H5Tget_size(type), '\0');
  if (H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) return "";
  return out.substr(0, out.find('\0'));
}

std::string ResultsFile::attribute(const std::string& path, const std::string& name) const {
  auto lock = io::hdf5_lock();
  if (path != "/" && !io::h5_exists(file_, path)) return "";
  io::H5Id obj(H5Oopen(file_, path.c_str(), H5P_DEFAULT));
  if (!obj.valid()) return "";
  return io::read_attr_string(obj, name);
}

std::vector<std::string> ResultsFile::children(const std::string& group) const {
  auto lock = io::hdf5_lock();
  std::vector<std::string> out;
  if (!io::h5_exists(file_, group)) return out;
  io::H5Id g(H5Gopen2(file_, group.c_str(), H5P_DEFAULT));
  if (!g.valid()) return out;
  H5G_info_t info;
  if (H5Gget_info(g, &info) < 0) return out;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char buf[512];
    if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) > 0)
      out.emplace_back(buf);
  }
  return out;
}

}  // namespace granpipe::report
