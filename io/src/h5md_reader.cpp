#include "granpipe_io/h5md_reader.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "granpipe/error.hpp"
#include "granpipe_io/h5md_names.hpp"
#include "granpipe_io/kinematics.hpp"
#include "granpipe_io/unit_styles.hpp"

namespace granpipe::io {

struct H5mdReader::Element {
  std::string path;  // e.g. "particles/all/position"
  H5Id value;
  DType dtype = DType::kFloat64;
  bool time_dependent = true;
  std::vector<hsize_t> dims;        // full dataset dims
  std::vector<std::int64_t> steps;  // empty when time-independent
  bool same_steps_as_position = false;
};

namespace {
const char* standard_shape_name(const std::string& n) {
  if (n == particle_col::kPosition || n == particle_col::kVelocity || n == particle_col::kForce)
    return "vector";
  if (n == particle_col::kAngularVelocity || n == particle_col::kRotation) return "axial";
  return "";
}
}  // namespace

void H5mdReader::fail(const std::string& what, std::int64_t frame) const {
  if (frame >= 0) throw FileIOError(path_, what, {}, frame);
  throw FileIOError(path_, what);
}

H5mdReader::H5mdReader(const std::string& path) : path_(path) {
  auto lock = hdf5_lock();
  hdf5_quiet();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) fail("cannot open file (does it exist and is it readable?)");
    std::fclose(f);
    fail("not a readable HDF5 file (truncated or not HDF5?)");
  }
  file_ = H5Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file_.valid()) fail("cannot open HDF5 file (truncated or corrupt?): " + hdf5_error_text());
  if (!h5_exists(file_, "h5md")) fail("missing required group 'h5md' (not an H5MD file)");
  const std::string P = h5md_names::kParticles;
  if (!h5_exists(file_, P)) fail("missing required group '" + P + "'");
  if (!h5_exists(file_, P + "/box")) fail("missing required group '" + P + "/box'");
  {
    H5Id box(H5Gopen2(file_, (P + "/box").c_str(), H5P_DEFAULT));
    auto dimv = read_attr_ints(box, "dimension");
    if (dimv.size() != 1 || (dimv[0] != 2 && dimv[0] != 3))
      fail("element '" + P + "/box': attribute 'dimension' must be 2 or 3");
    info_.dim = static_cast<int>(dimv[0]);
    // boundary: string array of "periodic" / "none"
    if (H5Aexists(box, "boundary") > 0) {
      H5Id attr(H5Aopen(box, "boundary", H5P_DEFAULT));
      H5Id type(H5Aget_type(attr));
      H5Id space(H5Aget_space(attr));
      const hssize_t n = H5Sget_simple_extent_npoints(space);
      if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) <= 0 && n == info_.dim) {
        const size_t sz = H5Tget_size(type);
        std::vector<char> buf(sz * n + 1, '\0');
        H5Aread(attr, type, buf.data());
        for (int a = 0; a < info_.dim; ++a)
          periodic_[a] =
              std::string(buf.data() + a * sz, strnlen(buf.data() + a * sz, sz)) == "periodic";
      }
    }
  }
  info_.path = path;
  info_.inputs = {path};
  info_.format = "h5md";
  if (h5_exists(file_, "h5md/modules/units")) {
    // Our writer names a LAMMPS style as the system; another system (H5MD's "SI", which
    // allows prefixed units) is left undeclared rather than guessed.
    H5Id units(H5Gopen2(file_, "h5md/modules/units", H5P_DEFAULT));
    const std::string system = read_attr_string(units, "system");
    if (find_unit_style(system)) info_.units = system;
  }

  // Discover elements: time-dependent groups (value/step) or plain datasets.
  auto add_element = [&](const std::string& epath) {
    auto e = std::make_unique<Element>();
    e->path = epath;
    H5O_info_t oinfo;
    if (H5Oget_info_by_name2(file_, epath.c_str(), &oinfo, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return;
    std::string vpath = epath;
    if (oinfo.type == H5O_TYPE_GROUP) {
      if (!h5_exists(file_, epath + "/value")) return;
      vpath = epath + "/value";
      if (!h5_exists(file_, epath + "/step"))
        fail("element '" + epath + "': has 'value' but no 'step'");
      H5Id sds(H5Dopen2(file_, (epath + "/step").c_str(), H5P_DEFAULT));
      H5Id sspace(H5Dget_space(sds));
      const int rank = H5Sget_simple_extent_ndims(sspace);
      if (rank == 0) {
        // H5MD 1.1 fixed interval: step is the increment, attribute offset the first step.
        std::int64_t inc = 0;
        H5Dread(sds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &inc);
        auto off = read_attr_ints(sds, "offset");
        e->steps.push_back(off.empty() ? 0 : off[0]);
        e->steps.push_back(-inc);  // marker: expanded below once the value length is known
      } else {
        // One dimension only: its extent sizes the buffer H5Dread fills with every value
        // (found by fuzz_h5md: a 2-D step overflowed it).
        if (rank != 1)
          fail("element '" + epath + "': 'step' must be a scalar or 1-D (it has rank " +
               std::to_string(rank) + ")");
        hsize_t n = 0;
        H5Sget_simple_extent_dims(sspace, &n, nullptr);
        e->steps.resize(n);
        if (n && H5Dread(sds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, e->steps.data()) < 0)
          fail("element '" + epath + "': cannot read 'step': " + hdf5_error_text());
      }
    } else if (oinfo.type == H5O_TYPE_DATASET) {
      e->time_dependent = false;
    } else {
      return;
    }
    e->value = H5Id(H5Dopen2(file_, vpath.c_str(), H5P_DEFAULT));
    if (!e->value.valid())
      fail("element '" + epath + "': cannot open '" + vpath + "': " + hdf5_error_text());
    H5Id type(H5Dget_type(e->value));
    if (!dtype_from_h5(type, e->dtype)) return;  // strings etc.: not a column
    H5Id space(H5Dget_space(e->value));
    const int rank = H5Sget_simple_extent_ndims(space);
    e->dims.resize(rank);
    H5Sget_simple_extent_dims(space, e->dims.data(), nullptr);
    if (e->time_dependent && e->steps.size() == 2 && e->steps[1] <= 0 && !e->dims.empty()) {
      const std::int64_t first = e->steps[0], inc = -e->steps[1];
      e->steps.resize(e->dims[0]);
      for (size_t k = 0; k < e->steps.size(); ++k)
        e->steps[k] = first + inc * static_cast<std::int64_t>(k);
    }
    if (e->time_dependent && (e->dims.empty() || e->dims[0] != e->steps.size()))
      fail("element '" + epath + "': 'value' has " +
           std::to_string(e->dims.empty() ? 0 : e->dims[0]) + " samples but 'step' has " +
           std::to_string(e->steps.size()));
    elements_[epath] = std::move(e);
  };

  std::vector<std::string> names;
  auto list = [&](const std::string& group, std::vector<std::string>& out) {
    if (!h5_exists(file_, group)) return;
    H5Id g(H5Gopen2(file_, group.c_str(), H5P_DEFAULT));
    H5G_info_t gi;
    H5Gget_info(g, &gi);
    for (hsize_t k = 0; k < gi.nlinks; ++k) {
      char buf[512];
      if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf, H5P_DEFAULT) >
          0)
        out.push_back(buf);
    }
  };
  list(P, names);
  for (const auto& n : names)
    if (n != "box") add_element(P + "/" + n);
  add_element(P + "/box/edges");
  add_element(P + "/box/offset");
  std::vector<std::string> conn;
  list("connectivity", conn);
  for (const auto& n : conn) add_element("connectivity/" + n);
  add_element(h5md_names::kCellVelocityGradient);

  Element* pos = find(P + "/position");
  if (!pos) fail("missing required element '" + P + "/position'");
  if (!pos->time_dependent)
    fail("element '" + P + "/position' must be time-dependent (a group with step/value)");
  const auto d = static_cast<hsize_t>(info_.dim);
  if (pos->dims.size() != 3 || pos->dims[2] != d)
    fail("element '" + P + "/position': value must have shape (frames, particles, " +
         std::to_string(d) + "), got rank " + std::to_string(pos->dims.size()));
  if (!find(P + "/box/edges")) fail("missing required element '" + P + "/box/edges'");
  steps_ = pos->steps;
  info_.frames = static_cast<std::int64_t>(steps_.size());
  if (h5_exists(file_, P + "/position/time")) {
    H5Id tds(H5Dopen2(file_, (P + "/position/time").c_str(), H5P_DEFAULT));
    H5Id tspace(H5Dget_space(tds));
    if (H5Sget_simple_extent_ndims(tspace) == 1 &&
        H5Sget_simple_extent_npoints(tspace) == info_.frames) {
      times_.resize(steps_.size());
      if (!times_.empty())
        H5Dread(tds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times_.data());
    }
  }
  if (times_.empty()) {  // H5MD 1.1 allows no time: report time in steps
    times_.resize(steps_.size());
    for (size_t k = 0; k < steps_.size(); ++k) times_[k] = static_cast<double>(steps_[k]);
  }
  for (auto& [name, e] : elements_) e->same_steps_as_position = e->steps == steps_;

  // Columns on offer.
  for (const auto& [epath, e] : elements_) {
    if (epath.rfind(P + "/", 0) != 0 || epath.find("/box/") != std::string::npos) continue;
    ColumnSpec c;
    c.name = epath.substr(P.size() + 1);
    c.dtype = e->dtype;
    const size_t rank_row = e->dims.size() - (e->time_dependent ? 1 : 0);  // dims of (N, ...)
    c.shape = rank_row <= 1 ? Shape::kScalar : rank_row == 2 ? Shape::kVector : Shape::kTensor;
    if (std::string(standard_shape_name(c.name)) == "axial") c.shape = Shape::kAxial;
    info_.particle_columns.push_back(c);
  }
  const std::string C = h5md_names::kContacts;
  if (Element* ce = find(C)) {
    if (ce->dims.size() != 3 || ce->dims[2] != 2)
      fail("element '" + C + "': value must have shape (frames, contacts, 2)");
    info_.has_contacts = true;
    for (const auto& [epath, e] : elements_)
      if (epath.rfind(C + "_", 0) == 0) {
        ColumnSpec c;
        c.name = epath.substr(C.size() + 1);
        c.dtype = e->dtype;
        c.shape = e->dims.size() <= 2   ? Shape::kScalar
                  : e->dims.size() == 3 ? Shape::kVector
                                        : Shape::kTensor;
        info_.contact_columns.push_back(c);
      }
  }
  info_.has_cell_velocity_gradient = find(h5md_names::kCellVelocityGradient) != nullptr;
  const bool velocities = find(std::string(h5md_names::kParticles) + "/velocity") != nullptr;
  if (velocities) info_.rates = "velocity (H5MD particles velocity element)";
  if (info_.has_cell_velocity_gradient)
    info_.mean_field = "cell: the file's cell velocity gradient";
  else if (velocities)
    info_.mean_field = "least-squares fit to particle velocities (no cell velocity gradient)";
}

H5mdReader::~H5mdReader() {
  auto lock = hdf5_lock();
  elements_.clear();
  file_.reset();
}

H5mdReader::Element* H5mdReader::find(const std::string& path) {
  auto it = elements_.find(path);
  return it == elements_.end() ? nullptr : it->second.get();
}

std::int64_t H5mdReader::sample_of(const Element& e, std::int64_t frame) const {
  if (!e.time_dependent) return 0;
  if (e.same_steps_as_position) return frame;
  const std::int64_t step = steps_[frame];
  auto it = std::lower_bound(e.steps.begin(), e.steps.end(), step);
  if (it != e.steps.end() && *it == step) return it - e.steps.begin();
  auto lin = std::find(e.steps.begin(), e.steps.end(), step);  // unsorted steps: linear fallback
  return lin == e.steps.end() ? -1 : lin - e.steps.begin();
}

void H5mdReader::read_row(const Element& e, std::int64_t sample, std::int64_t frame, void* out,
                          std::size_t rows_wanted, std::size_t values) const {
  const size_t rank = e.dims.size();
  std::vector<hsize_t> start(rank, 0), count(e.dims);
  size_t first = 0;
  if (e.time_dependent) {
    start[0] = static_cast<hsize_t>(sample);
    count[0] = 1;
    first = 1;
  }
  if (rank > first && rows_wanted != static_cast<size_t>(-1))
    count[first] = std::min<hsize_t>(count[first], rows_wanted);
  // The selection must fill the caller's buffer exactly: a sample of another shape (box edges
  // of 5 x 5 in 2D, an id table with a third axis) would otherwise be written past its end
  // (found by fuzz_h5md).
  std::size_t selected = 1;
  for (auto c : count) selected *= static_cast<std::size_t>(c);
  if (selected != values)
    fail("element '" + e.path + "': a sample holds " + std::to_string(selected) + " values where " +
             std::to_string(values) +
             " are expected (its shape does not fit the box dimension or the particle count)",
         frame);
  if (selected == 0) return;
  H5Id fspace(H5Dget_space(e.value));
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  H5Id mspace(H5Screate_simple(static_cast<int>(rank), count.data(), nullptr));
  if (H5Dread(e.value, h5_native_type(e.dtype), mspace, fspace, H5P_DEFAULT, out) < 0)
    fail("element '" + e.path + "': cannot read (truncated file?): " + hdf5_error_text(), frame);
}

void H5mdReader::read_slots(const Element& e, std::int64_t sample, std::int64_t frame,
                            const std::vector<std::size_t>& slots, std::size_t span,
                            Column& col) const {
  // Slots 0..n-1 without gaps (the usual case): read straight into the column.
  const std::size_t values = span * static_cast<std::size_t>(col.components());
  if (slots.size() == span) return read_row(e, sample, frame, col.data(), span, values);
  const std::size_t esize = dtype_size(col.dtype()) * static_cast<std::size_t>(col.components());
  std::vector<std::byte> raw(span * esize);
  read_row(e, sample, frame, raw.data(), span, values);
  auto* dst = static_cast<std::byte*>(col.data());
  for (std::size_t r = 0; r < slots.size(); ++r)
    std::memcpy(dst + r * esize, raw.data() + slots[r] * esize, esize);
}

FrameInfo H5mdReader::read_info(std::int64_t index) {
  if (index < 0 || index >= info_.frames)
    fail("frame " + std::to_string(index) + " out of range (file has " +
         std::to_string(info_.frames) + " frames)");
  auto lock = hdf5_lock();
  FrameInfo fi;
  fi.index = index;
  fi.step = steps_[index];
  fi.time = times_[index];
  fi.dim = info_.dim;
  const int d = info_.dim;
  const std::string P = h5md_names::kParticles;
  Element* edges = find(P + "/box/edges");
  const std::int64_t s = sample_of(*edges, index);
  if (s < 0)
    fail("element '" + edges->path + "' has no sample at step " + std::to_string(fi.step), index);
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  const size_t erank = edges->dims.size() - (edges->time_dependent ? 1 : 0);
  if (erank == 2) {
    std::vector<double> m(d * d);
    read_row(*edges, s, index, m.data(), -1, m.size());
    for (int p = 0; p < d; ++p)
      for (int q = 0; q < d; ++q) h(q, p) = m[p * d + q];  // rows of edges are cell vectors
  } else {
    std::vector<double> v(d);
    read_row(*edges, s, index, v.data(), -1, v.size());
    for (int p = 0; p < d; ++p) h(p, p) = v[p];
  }
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (Element* off = find(P + "/box/offset")) {
    const std::int64_t so = sample_of(*off, index);
    if (so >= 0) {
      std::vector<double> v(d);
      read_row(*off, so, index, v.data(), -1, v.size());
      for (int p = 0; p < d; ++p) origin[p] = v[p];
    }
  }
  for (int p = 0; p < d; ++p)
    for (int q = 0; q < d; ++q)
      if (!std::isfinite(h(p, q)))
        fail("element '" + edges->path + "': box edges are not finite", index);
  try {
    fi.cell = Cell(d, h, origin, periodic_);
  } catch (const InputError& e) {
    fail("element '" + edges->path + "': " + e.what(), index);
  }
  if (Element* l = find(h5md_names::kCellVelocityGradient)) {
    const std::int64_t sl = sample_of(*l, index);
    if (sl >= 0) {
      std::vector<double> m(d * d);
      read_row(*l, sl, index, m.data(), -1, m.size());
      Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
      for (int p = 0; p < d; ++p)
        for (int q = 0; q < d; ++q) L(p, q) = m[p * d + q];
      fi.cell_velocity_gradient = L;
    }
  }
  return fi;
}

Frame H5mdReader::read(std::int64_t index, const ColumnRequest& request) {
  Frame f;
  f.info = read_info(index);
  auto lock = hdf5_lock();
  const int d = info_.dim;
  const std::string P = h5md_names::kParticles;
  Element* pos = find(P + "/position");
  const std::size_t nmax = pos->dims[1];

  // Which slots hold particles: id >= 0 (H5MD fill -1 marks an absent particle).
  std::vector<std::int64_t> ids(nmax);
  Element* ide = find(P + "/id");
  if (ide) {
    const std::int64_t s = sample_of(*ide, index);
    if (s < 0)
      fail("element '" + ide->path + "' has no sample at step " + std::to_string(f.info.step),
           index);
    if (ide->dims.size() < 2 || ide->dims[1] != nmax)
      fail("element '" + ide->path + "': has " +
               std::to_string(ide->dims.size() < 2 ? 0 : ide->dims[1]) + " slots, position has " +
               std::to_string(nmax),
           index);
    std::vector<std::int64_t> raw(nmax);
    read_row(*ide, s, index, raw.data(), -1, raw.size());
    ids = raw;
  } else {
    for (size_t k = 0; k < nmax; ++k) ids[k] = static_cast<std::int64_t>(k);
  }
  std::vector<std::size_t> slots;
  slots.reserve(nmax);
  for (size_t k = 0; k < nmax; ++k)
    if (ids[k] >= 0) slots.push_back(k);
  const std::size_t n = slots.size();
  // Rows kept only up to the last present slot: a shrinking frame is a prefix in practice.
  const std::size_t span = slots.empty() ? 0 : slots.back() + 1;

  f.particles = Table(RowKind::kParticle, n, d);
  {
    auto out = f.particles.add_values<std::int64_t>(particle_col::kId);
    std::unordered_map<std::int64_t, std::size_t> seen;
    seen.reserve(n);
    for (size_t r = 0; r < n; ++r) {
      out[r] = ids[slots[r]];
      if (!seen.emplace(out[r], r).second)
        fail("element '" + P + "/id': duplicate particle id " + std::to_string(out[r]), index);
    }
  }
  auto wanted = [&](const std::string& name) {
    return request.all || request.particle_columns.count(name);
  };
  for (const auto& spec : info_.particle_columns) {
    if (spec.name == particle_col::kId || !wanted(spec.name)) continue;
    Element* e = find(P + "/" + spec.name);
    const std::int64_t s = sample_of(*e, index);
    if (s < 0) {
      if (request.all) continue;  // absent at this step: not a column of this frame
      fail("element '" + e->path + "' has no sample at step " + std::to_string(f.info.step), index);
    }
    const size_t first = e->time_dependent ? 1 : 0;
    if (e->dims.size() <= first || e->dims[first] < span)
      fail("element '" + e->path + "': has " +
               std::to_string(e->dims.size() > first ? e->dims[first] : 0) +
               " rows, position has " + std::to_string(span),
           index);
    std::size_t comps = 1;
    for (size_t k = first + 1; k < e->dims.size(); ++k) comps *= e->dims[k];
    const int expect = shape_components(spec.shape, d);
    if (static_cast<int>(comps) != expect && (spec.shape != Shape::kScalar))
      fail("element '" + e->path + "': rows have " + std::to_string(comps) +
               " components, expected " + std::to_string(expect) + " (" +
               std::string(shape_name(spec.shape)) + " in " + std::to_string(d) + "D)",
           index);
    Column& col = f.particles.add_raw(spec.name, spec.dtype, spec.shape, static_cast<int>(comps));
    read_slots(*e, s, index, slots, span, col);
  }
  if (auto* pc = f.particles.find(particle_col::kPosition)) {
    const auto v = pc->values<double>();
    const auto idv = f.particles.column(particle_col::kId).values<std::int64_t>();
    for (size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        fail("element '" + P + "/position': coordinate of particle id " +
                 std::to_string(idv[k / d]) + " is not finite (" + std::to_string(v[k]) + ")",
             index);
  }

  if (auto* rc = f.particles.find(particle_col::kRadius)) {
    const auto r = rc->values<double>();
    const auto idv = f.particles.column(particle_col::kId).values<std::int64_t>();
    for (size_t k = 0; k < r.size(); ++k)
      if (!(r[k] >= 0) || !std::isfinite(r[k]))
        fail("element '" + P + "/radius': the radius of particle id " + std::to_string(idv[k]) +
                 " is " + std::to_string(r[k]) + " (a radius is finite and >= 0)",
             index);
  }

  if (info_.has_contacts && (request.all || request.contacts)) {
    const std::string C = h5md_names::kContacts;
    Element* ce = find(C);
    const std::int64_t s = sample_of(*ce, index);
    if (s >= 0) {
      if (ce->dims.size() != 3 || ce->dims[2] != 2)
        fail("element '" + ce->path + "': value must have shape (frames, contacts, 2)", index);
      const std::size_t mmax = ce->dims[1];
      std::vector<std::int64_t> pairs(2 * mmax);
      read_row(*ce, s, index, pairs.data(), -1, pairs.size());
      std::unordered_map<std::int64_t, std::int64_t> row_of;
      row_of.reserve(n);
      const auto idv = f.particles.column(particle_col::kId).values<std::int64_t>();
      for (size_t r = 0; r < n; ++r) row_of[idv[r]] = static_cast<std::int64_t>(r);
      std::vector<std::size_t> cslots;
      for (size_t k = 0; k < mmax; ++k)
        if (pairs[2 * k] >= 0) cslots.push_back(k);
      const std::size_t m = cslots.size();
      const std::size_t cspan = cslots.empty() ? 0 : cslots.back() + 1;
      Table ct(RowKind::kContact, m, d);
      auto ci = ct.add_values<std::int64_t>(contact_col::kI);
      auto cj = ct.add_values<std::int64_t>(contact_col::kJ);
      for (size_t r = 0; r < m; ++r) {
        for (int side = 0; side < 2; ++side) {
          const std::int64_t id = pairs[2 * cslots[r] + side];
          auto it = row_of.find(id);
          if (it == row_of.end())
            fail("element '" + C + "': contact " + std::to_string(cslots[r]) +
                     " names particle id " + std::to_string(id) + ", which the frame lacks",
                 index);
          (side == 0 ? ci : cj)[r] = it->second;
        }
      }
      auto cwanted = [&](const std::string& name) {
        return request.all || name == contact_col::kShift || request.contact_columns.count(name);
      };
      for (const auto& spec : info_.contact_columns) {
        if (!cwanted(spec.name)) continue;
        Element* e = find(C + "_" + spec.name);
        const std::int64_t se = sample_of(*e, index);
        if (se < 0)
          fail("element '" + e->path + "' has no sample at step " + std::to_string(f.info.step),
               index);
        if (e->dims.size() < 2 || e->dims[1] < cspan)
          fail("element '" + e->path + "': fewer rows than '" + C + "'", index);
        std::size_t comps = 1;
        for (size_t k = 2; k < e->dims.size(); ++k) comps *= e->dims[k];
        Column& col = ct.add_raw(spec.name, spec.dtype, spec.shape, static_cast<int>(comps));
        read_slots(*e, se, index, cslots, cspan, col);
        if (spec.dtype == DType::kFloat64) {  // a NaN force would shift every stress silently
          const auto v = col.values<double>();
          for (size_t k = 0; k < v.size(); ++k)
            if (!std::isfinite(v[k]))
              fail("element '" + e->path + "': contact " + std::to_string(cslots[k / comps]) +
                       " (particle ids " + std::to_string(pairs[2 * cslots[k / comps]]) + " and " +
                       std::to_string(pairs[2 * cslots[k / comps] + 1]) + ") has a non-finite " +
                       spec.name + " (" + std::to_string(v[k]) + ")",
                   index);
        }
      }
      if (!ct.has(contact_col::kShift))
        ct.add_raw(contact_col::kShift, DType::kInt32, Shape::kVector, d);
      f.contacts = std::move(ct);
    } else if (!request.all) {
      fail("element '" + C + "' has no sample at step " + std::to_string(f.info.step), index);
    }
  }
  if (f.particles.has(particle_col::kVelocity)) f.info.rates = RateSource::kVelocity;
  set_mean_field(f);
  return f;
}

}  // namespace granpipe::io
