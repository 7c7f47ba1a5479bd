#include "granpipe_io/h5md_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "granpipe/error.hpp"
#include "granpipe/version.hpp"
#include "granpipe_io/h5md_names.hpp"

namespace granpipe::io {

struct H5mdWriter::Element {
  H5Id group, value, step, time;
  DType dtype;
  bool per_row;
  std::vector<hsize_t> inner;  // trailing dims of one row (empty for scalars)
  hsize_t frames = 0, rows = 0;
};

namespace {
H5Id create_extendable(hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                       const std::vector<hsize_t>& chunk, const void* fill) {
  std::vector<hsize_t> maxdims(dims.size(), H5S_UNLIMITED);
  for (size_t k = 2; k < dims.size(); ++k) maxdims[k] = dims[k];
  H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()));
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
  H5Pset_obj_track_times(dcpl, false);
  if (fill) H5Pset_fill_value(dcpl, type, fill);
  H5Id ds(H5Dcreate2(loc, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
  if (!ds.valid())
    throw Error(std::string("h5md: cannot create dataset ") + name + ": " + hdf5_error_text());
  return ds;
}
}  // namespace

H5mdWriter::H5mdWriter(const std::string& path, int dim, H5mdWriterOptions options)
    : path_(path), dim_(dim) {
  if (dim != 2 && dim != 3)
    throw InputError("h5md: dimension must be 2 or 3 (got " + std::to_string(dim) + ")");
  if (!options.units.empty()) units_ = &unit_style(options.units, "h5md: " + path);
  auto lock = hdf5_lock();
  hdf5_quiet();
  H5Id fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS));
  file_ = H5Id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl));
  if (!file_.valid()) throw FileIOError(path, "cannot create H5MD file: " + hdf5_error_text());
  H5Id h5md = ensure_group(file_, "h5md");
  write_attr_ints(h5md, "version", {1, 1});
  H5Id author = ensure_group(h5md, "author");
  write_attr_string(author, "name", options.author);
  H5Id creator = ensure_group(h5md, "creator");
  write_attr_string(creator, "name", options.creator);
  write_attr_string(
      creator, "version",
      options.creator_version.empty() ? GRANPIPE_VERSION_STRING : options.creator_version);
  if (units_) {
    // H5MD 1.1's units module. `system` names the style as LAMMPS does; a reduced style (lj)
    // is declared here and leaves every `unit` out, which is how H5MD marks a number as
    // having none.
    H5Id units = ensure_group(h5md, "modules/units");
    write_attr_ints(units, "version", {1, 0});
    write_attr_string(units, "system", std::string(units_->name));
  }
  H5Id box = ensure_group(file_, std::string(h5md_names::kParticles) + "/box");
  {
    H5Id space(H5Screate(H5S_SCALAR));
    const std::int32_t d = dim;
    H5Id attr(H5Acreate2(box, "dimension", H5T_NATIVE_INT32, space, H5P_DEFAULT, H5P_DEFAULT));
    H5Awrite(attr, H5T_NATIVE_INT32, &d);
  }
}

H5mdWriter::~H5mdWriter() {
  auto lock = hdf5_lock();
  elements_.clear();
  file_.reset();
}

H5mdWriter::Element& H5mdWriter::element(const std::string& group_path, DType dtype, bool per_row,
                                         const std::vector<hsize_t>& inner, double fill,
                                         Dimension unit, std::size_t first_rows) {
  auto it = elements_.find(group_path);
  if (it != elements_.end()) {
    if (it->second->dtype != dtype || it->second->inner != inner)
      throw InputError("h5md: column for '" + group_path +
                       "' changed type or shape between frames");
    return *it->second;
  }
  auto e = std::make_unique<Element>();
  e->dtype = dtype;
  e->per_row = per_row;
  e->inner = inner;
  e->group = ensure_group(file_, group_path);
  std::vector<hsize_t> dims{0}, chunk{1};
  if (per_row) {
    // HDF5 stores edge chunks whole: size them to the first frame's rows (with room to grow)
    // so a small trajectory is not padded to a large chunk.
    dims.push_back(0);
    chunk.push_back(std::clamp<hsize_t>(first_rows + first_rows / 4, 64, 16384));
  }
  for (auto d : inner) {
    dims.push_back(d);
    chunk.push_back(d);
  }
  const hid_t type = h5_native_type(dtype);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::int64_t ifill = static_cast<std::int64_t>(fill);
  const std::int32_t ifill32 = static_cast<std::int32_t>(fill);
  const std::uint8_t ufill = 0;
  const void* fillp = dtype == DType::kFloat64
                          ? static_cast<const void*>(std::isnan(fill) ? &nan : &fill)
                      : dtype == DType::kInt64 ? static_cast<const void*>(&ifill)
                      : dtype == DType::kInt32 ? static_cast<const void*>(&ifill32)
                                               : static_cast<const void*>(&ufill);
  e->value = create_extendable(e->group, "value", type, dims, chunk, fillp);
  e->step = create_extendable(e->group, "step", H5T_NATIVE_INT64, {0}, {1024}, nullptr);
  e->time = create_extendable(e->group, "time", H5T_NATIVE_DOUBLE, {0}, {1024}, nullptr);
  if (units_ && !units_->reduced) {
    write_attr_vlen_string(e->time, "unit", std::string(units_->h5md[int(Dimension::kTime)]));
    if (unit != Dimension::kNone)
      write_attr_vlen_string(e->value, "unit", std::string(units_->h5md[int(unit)]));
  }
  return *elements_.emplace(group_path, std::move(e)).first->second;
}

void H5mdWriter::append_element(Element& e, std::int64_t step, double time, std::size_t rows,
                                const void* data) {
  const hsize_t t = e.frames;
  std::vector<hsize_t> dims{t + 1}, start{t}, count{1};
  if (e.per_row) {
    e.rows = std::max<hsize_t>(e.rows, rows);
    dims.push_back(e.rows);
    start.push_back(0);
    count.push_back(rows);
  }
  for (auto d : e.inner) {
    dims.push_back(d);
    start.push_back(0);
    count.push_back(d);
  }
  auto fail = [&](const char* what) {
    throw FileIOError(path_, std::string("h5md: cannot ") + what + ": " + hdf5_error_text(), {},
                      frames_);
  };
  if (H5Dset_extent(e.value, dims.data()) < 0) fail("extend value");
  bool empty = false;
  for (auto c : count) empty |= c == 0;
  if (!empty) {
    H5Id fspace(H5Dget_space(e.value));
    H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
    H5Id mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
    if (H5Dwrite(e.value, h5_native_type(e.dtype), mspace, fspace, H5P_DEFAULT, data) < 0)
      fail("write value");
  }
  auto put = [&](H5Id& ds, hid_t type, const void* v) {
    hsize_t n = t + 1, s = t, one = 1;
    if (H5Dset_extent(ds, &n) < 0) fail("extend step/time");
    H5Id fspace(H5Dget_space(ds));
    H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &s, nullptr, &one, nullptr);
    H5Id mspace(H5Screate_simple(1, &one, nullptr));
    if (H5Dwrite(ds, type, mspace, fspace, H5P_DEFAULT, v) < 0) fail("write step/time");
  };
  put(e.step, H5T_NATIVE_INT64, &step);
  put(e.time, H5T_NATIVE_DOUBLE, &time);
  e.frames = t + 1;
}

void H5mdWriter::append(const Frame& f) {
  if (f.info.dim != dim_)
    throw InputError("h5md: frame has dimension " + std::to_string(f.info.dim) + ", file has " +
                     std::to_string(dim_));
  auto lock = hdf5_lock();
  const auto d = static_cast<hsize_t>(dim_);
  const std::int64_t step = f.info.step;
  const double time = f.info.time;
  const std::string P = h5md_names::kParticles;

  if (frames_ == 0) {
    H5Id box(H5Gopen2(file_, (P + "/box").c_str(), H5P_DEFAULT));
    const hsize_t n = d;
    H5Id type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type, 8);
    H5Id space(H5Screate_simple(1, &n, nullptr));
    char buf[3][8] = {};                         // fixed-length, NUL-padded: "periodic" fills all 8
    for (int a = 0; a < std::min(dim_, 3); ++a)  // dim_ is 2 or 3; the bound tells GCC so
      std::memcpy(buf[a], f.info.cell.periodic(a) ? "periodic" : "none\0\0\0\0", 8);
    H5Id attr(H5Acreate2(box, "boundary", type, space, H5P_DEFAULT, H5P_DEFAULT));
    H5Awrite(attr, type, buf);
  }
  // Box: edges as a d x d matrix whose rows are the cell vectors (H5MD), i.e. h transposed.
  std::vector<double> edges(d * d), offset(d);
  for (int p = 0; p < dim_; ++p) {
    offset[p] = f.info.cell.origin()[p];
    for (int q = 0; q < dim_; ++q) edges[p * d + q] = f.info.cell.h()(q, p);
  }
  append_element(element(P + "/box/edges", DType::kFloat64, false, {d, d}, 0.0, Dimension::kLength),
                 step, time, 0, edges.data());
  append_element(element(P + "/box/offset", DType::kFloat64, false, {d}, 0.0, Dimension::kLength),
                 step, time, 0, offset.data());

  const std::size_t n = f.particles.rows();
  if (!f.particles.has(particle_col::kId))
    throw InputError("h5md: the particle table has no 'id' column");
  for (const auto& c : f.particles.columns()) {
    std::vector<hsize_t> inner;
    if (c.components() > 1 || c.shape() == Shape::kVector)
      inner.push_back(static_cast<hsize_t>(c.components()));
    if (c.shape() == Shape::kTensor) inner = {d, d};
    const double fill =
        c.name() == particle_col::kId ? -1.0 : std::numeric_limits<double>::quiet_NaN();
    auto& e =
        element(P + "/" + c.name(), c.dtype(), true, inner,
                c.dtype() == DType::kFloat64 ? fill : (c.name() == particle_col::kId ? -1.0 : 0.0),
                particle_column_dimension(c.name()), n);
    append_element(e, step, time, n, c.data());
  }

  if (f.contacts) {
    const Table& ct = *f.contacts;
    const std::size_t m = ct.rows();
    // Contacts are stored by particle id (robust to reordering), pairs (id_i, id_j).
    const auto ids = f.particles.column(particle_col::kId).values<std::int64_t>();
    const auto ci = ct.column(contact_col::kI).values<std::int64_t>();
    const auto cj = ct.column(contact_col::kJ).values<std::int64_t>();
    std::vector<std::int64_t> pairs(2 * m);
    for (std::size_t k = 0; k < m; ++k) {
      if (ci[k] < 0 || cj[k] < 0 || static_cast<std::size_t>(ci[k]) >= n ||
          static_cast<std::size_t>(cj[k]) >= n)
        throw InputError("h5md: contact " + std::to_string(k) +
                         " names a particle row outside the frame");
      pairs[2 * k] = ids[ci[k]];
      pairs[2 * k + 1] = ids[cj[k]];
    }
    const std::string C = h5md_names::kContacts;
    append_element(element(C, DType::kInt64, true, {2}, -1.0, Dimension::kNone, m), step, time, m,
                   pairs.data());
    for (const auto& c : ct.columns()) {
      if (c.name() == contact_col::kI || c.name() == contact_col::kJ) continue;
      std::vector<hsize_t> inner;
      if (c.components() > 1 || c.shape() == Shape::kVector)
        inner.push_back(static_cast<hsize_t>(c.components()));
      if (c.shape() == Shape::kTensor) inner = {d, d};
      auto& e =
          element(C + "_" + c.name(), c.dtype(), true, inner,
                  c.dtype() == DType::kFloat64 ? std::numeric_limits<double>::quiet_NaN() : 0.0,
                  contact_column_dimension(c.name()), m);
      append_element(e, step, time, m, c.data());
    }
  }
  if (f.info.cell_velocity_gradient) {
    std::vector<double> l(d * d);
    for (int p = 0; p < dim_; ++p)
      for (int q = 0; q < dim_; ++q) l[p * d + q] = (*f.info.cell_velocity_gradient)(p, q);
    append_element(element(h5md_names::kCellVelocityGradient, DType::kFloat64, false, {d, d}, 0.0,
                           Dimension::kRate),
                   step, time, 0, l.data());
  }
  ++frames_;
}

void H5mdWriter::flush() {
  auto lock = hdf5_lock();
  if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0)
    throw FileIOError(path_, "cannot flush: " + hdf5_error_text());
}

}  // namespace granpipe::io
