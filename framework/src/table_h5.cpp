#include "table_h5.hpp"

#include "granpipe_io/hdf5_util.hpp"

namespace granpipe {

using io::H5Id;

RowKind row_kind_from_name(const std::string& s) {
  for (int k = 0; k <= static_cast<int>(RowKind::kBin); ++k)
    if (row_kind_name(static_cast<RowKind>(k)) == s) return static_cast<RowKind>(k);
  throw InputError("results: unknown row kind '" + s + "'");
}

void write_table(hid_t loc, const std::string& group_path, const Table& t) {
  H5Id g = io::ensure_group(loc, group_path);
  io::write_attr_string(g, "row_kind", std::string(row_kind_name(t.row_kind())));
  io::write_attr_ints(g, "dim", {t.dim()});
  std::vector<std::int32_t> rows{static_cast<std::int32_t>(t.rows())};
  io::write_attr_ints(g, "rows", rows);
  std::string order;
  for (const auto& c : t.columns()) {
    std::vector<hsize_t> dims{t.rows()};
    if (c.shape() == Shape::kTensor && c.components() == t.dim() * t.dim()) {
      dims.push_back(static_cast<hsize_t>(t.dim()));
      dims.push_back(static_cast<hsize_t>(t.dim()));
    } else if (c.components() > 1 || c.shape() != Shape::kScalar) {
      dims.push_back(static_cast<hsize_t>(c.components()));
    }
    io::write_dataset(g, c.name(), c.dtype(), dims, c.data());
    H5Id ds(H5Dopen2(g, c.name().c_str(), H5P_DEFAULT));
    io::write_attr_string(ds, "shape", std::string(shape_name(c.shape())));
    order += (order.empty() ? "" : ",") + c.name();
  }
  io::write_attr_string(g, "columns", order);  // HDF5 lists links by name; keep our order
}

Table read_table(hid_t loc, const std::string& group_path) {
  H5Id g(H5Gopen2(loc, group_path.c_str(), H5P_DEFAULT));
  if (!g.valid()) throw InputError("results: no table at '" + group_path + "'");
  const RowKind kind = row_kind_from_name(io::read_attr_string(g, "row_kind"));
  const auto dimv = io::read_attr_ints(g, "dim");
  const auto rowsv = io::read_attr_ints(g, "rows");
  Table t(kind, rowsv.empty() ? 0 : static_cast<std::size_t>(rowsv[0]), dimv.empty() ? 3 : static_cast<int>(dimv[0]));
  const std::string order = io::read_attr_string(g, "columns");
  size_t start = 0;
  while (start < order.size()) {
    size_t comma = order.find(',', start);
    if (comma == std::string::npos) comma = order.size();
    const std::string name = order.substr(start, comma - start);
    start = comma + 1;
    H5Id ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT));
    H5Id type(H5Dget_type(ds));
    DType dt;
    if (!io::dtype_from_h5(type, dt)) throw InputError("results: column '" + name + "' has an unsupported type");
    H5Id space(H5Dget_space(ds));
    const int rank = H5Sget_simple_extent_ndims(space);
    std::vector<hsize_t> dims(rank);
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    int comps = 1;
    for (int k = 1; k < rank; ++k) comps *= static_cast<int>(dims[k]);
    const std::string sname = io::read_attr_string(ds, "shape");
    Shape shape = Shape::kScalar;
    for (int k = 0; k <= static_cast<int>(Shape::kAxial); ++k)
      if (shape_name(static_cast<Shape>(k)) == sname) shape = static_cast<Shape>(k);
    Column& c = t.add_raw(name, dt, shape, comps);
    if (c.size_bytes() > 0 && H5Dread(ds, io::h5_native_type(dt), H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data()) < 0)
      throw InputError("results: cannot read column '" + name + "': " + io::hdf5_error_text());
  }
  return t;
}

}  // namespace granpipe
