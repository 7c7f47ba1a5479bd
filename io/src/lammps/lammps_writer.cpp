#include "granpipe_io/lammps_writer.hpp"

#include <unistd.h>
#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <set>
#include <vector>

#include "granpipe/error.hpp"

namespace granpipe::io {

namespace {

void put(std::string& s, double v) {
  char buf[32];
  // Shortest text that reads back as the same double: exact and compact.
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}
void put(std::string& s, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

std::FILE* create(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw FileIOError(path, std::string("cannot create: ") + std::strerror(errno));
  return f;
}

void write_all(std::FILE* f, const std::string& s, const std::string& path) {
  if (std::fwrite(s.data(), 1, s.size(), f) != s.size())
    throw FileIOError(path, std::string("write failed: ") + std::strerror(errno));
}

/// The 3D box LAMMPS writes: h padded to 3x3 (2D: z of [-0.5, 0.5], periodic, as LAMMPS's
/// dimension 2 does), checked to be LAMMPS's restricted triclinic form.
struct Box3 {
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::array<bool, 3> periodic{true, true, true};
  bool triclinic = false;
};

Box3 box_of(const FrameInfo& fi) {
  const int d = fi.dim;
  Box3 b;
  b.h.topLeftCorner(d, d) = fi.cell.h().topLeftCorner(d, d);
  b.origin.head(d) = fi.cell.origin().head(d);
  if (d == 2) b.origin[2] = -0.5;
  for (int q = 0; q < d; ++q) b.periodic[q] = fi.cell.periodic(q);
  const double scale = b.h.cwiseAbs().maxCoeff();
  if (std::abs(b.h(1, 0)) > 1e-12 * scale || std::abs(b.h(2, 0)) > 1e-12 * scale ||
      std::abs(b.h(2, 1)) > 1e-12 * scale)
    throw InputError(
        "frame " + std::to_string(fi.index) +
        ": the cell is not upper triangular (a along x, b in the xy plane), which LAMMPS's "
        "restricted triclinic boxes need; rotate the frame first");
  b.h(1, 0) = b.h(2, 0) = b.h(2, 1) = 0;
  b.triclinic = b.h(0, 1) != 0 || b.h(0, 2) != 0 || b.h(1, 2) != 0;
  return b;
}

void put_box(std::string& s, const Box3& b) {
  s += "ITEM: BOX BOUNDS ";
  if (b.triclinic) s += "xy xz yz ";
  for (int q = 0; q < 3; ++q) s += b.periodic[q] ? (q < 2 ? "pp " : "pp") : (q < 2 ? "ff " : "ff");
  s += "\n";
  const double xlo = b.origin[0], ylo = b.origin[1], zlo = b.origin[2];
  const double xhi = xlo + b.h(0, 0), yhi = ylo + b.h(1, 1), zhi = zlo + b.h(2, 2);
  const double xy = b.h(0, 1), xz = b.h(0, 2), yz = b.h(1, 2);
  double lo[3] = {xlo, ylo, zlo}, hi[3] = {xhi, yhi, zhi};
  if (b.triclinic) {  // LAMMPS writes the bounding box of a triclinic cell (Howto triclinic)
    lo[0] = xlo + std::min({0.0, xy, xz, xy + xz});
    hi[0] = xhi + std::max({0.0, xy, xz, xy + xz});
    lo[1] = ylo + std::min(0.0, yz);
    hi[1] = yhi + std::max(0.0, yz);
  }
  const double tilt[3] = {xy, xz, yz};
  for (int q = 0; q < 3; ++q) {
    put(s, lo[q]);
    s += ' ';
    put(s, hi[q]);
    if (b.triclinic) {
      s += ' ';
      put(s, tilt[q]);
    }
    s += '\n';
  }
}

bool standard(const std::string& name) {
  static const std::set<std::string> names = {particle_col::kId,
                                              particle_col::kRadius,
                                              particle_col::kPosition,
                                              particle_col::kVelocity,
                                              particle_col::kAngularVelocity,
                                              particle_col::kForce,
                                              "image",
                                              "type",
                                              "torque"};
  return names.count(name) > 0;
}

}  // namespace

LammpsDumpWriter::LammpsDumpWriter(std::string atoms_path, std::string contacts_path)
    : atoms_path_(std::move(atoms_path)), contacts_path_(std::move(contacts_path)) {
  atoms_ = create(atoms_path_);
  if (!contacts_path_.empty()) contacts_ = create(contacts_path_);
}

LammpsDumpWriter::~LammpsDumpWriter() {
  if (atoms_) std::fclose(atoms_);
  if (contacts_) std::fclose(contacts_);
}

void LammpsDumpWriter::close() {
  for (auto [f, path] : {std::pair{&atoms_, &atoms_path_}, std::pair{&contacts_, &contacts_path_}})
    if (*f) {
      const bool ok = std::fflush(*f) == 0 && ::fsync(fileno(*f)) == 0;
      const bool closed = std::fclose(*f) == 0;
      *f = nullptr;
      if (!ok || !closed)
        throw FileIOError(*path, std::string("cannot flush: ") + std::strerror(errno));
    }
}

void LammpsDumpWriter::append(const Frame& f) {
  const int d = f.info.dim;
  const Box3 box = box_of(f.info);
  const Table& t = f.particles;
  const std::size_t n = t.rows();
  std::string head = "ITEM: TIMESTEP\n";
  put(head, f.info.step);
  head += "\n";
  std::string s = head + "ITEM: NUMBER OF ATOMS\n";
  put(s, static_cast<std::int64_t>(n));
  s += "\n";
  put_box(s, box);

  // Wrapped positions and image flags, whatever the source stored: LAMMPS's x is inside the
  // box, and x + h image is the particle's continuous position.
  const Column& xc = t.column(particle_col::kPosition);
  const Column* ic = t.find("image");
  std::vector<double> xw(n * 3, 0.0);
  std::vector<std::int64_t> img(n * 3, 0);
  const Eigen::Matrix3d h_inv = box.h.inverse();
  for (std::size_t r = 0; r < n; ++r) {
    Eigen::Vector3d x = box.origin;
    x[2] = 0;
    for (int q = 0; q < d; ++q) x[q] = xc.values<double>()[r * d + q];
    Eigen::Vector3d s_frac = h_inv * (x - box.origin);
    for (int q = 0; q < d; ++q) {
      std::int64_t k = 0;
      if (box.periodic[q] && std::isfinite(s_frac[q]))
        k = static_cast<std::int64_t>(std::floor(s_frac[q]));
      if (k != 0) x -= box.h.col(q) * static_cast<double>(k);
      img[r * 3 + q] = k + (ic ? ic->values<std::int32_t>()[r * d + q] : 0);
    }
    for (int q = 0; q < 3; ++q) xw[r * 3 + q] = q < d ? x[q] : 0.0;
  }

  struct Out {
    const Column* c;
    int component;  // -1: scalar
  };
  std::vector<Out> cols;
  // Always a type (1 when the frame has none): LAMMPS's read_dump ... add needs one to create
  // atoms, and OVITO colours by it.
  std::string names = "ITEM: ATOMS id type";
  const Column& id = t.column(particle_col::kId);
  const Column* type = t.find("type");
  if (const Column* c = t.find(particle_col::kRadius)) {
    names += " radius";
    cols.push_back({c, -1});
  }
  names += " x y z ix iy iz";
  auto vec = [&](const char* name, const char* prefix, const char* suffix_2d_axial) {
    const Column* c = t.find(name);
    if (!c) return;
    if (c->components() == 1) {  // an axial vector in 2D: its z component
      names += std::string(" ") + prefix + suffix_2d_axial;
      cols.push_back({c, 0});
      return;
    }
    for (int q = 0; q < c->components(); ++q) {
      names += std::string(" ") + prefix + "xyz"[q];
      cols.push_back({c, q});
    }
  };
  vec(particle_col::kVelocity, "v", "z");
  vec(particle_col::kAngularVelocity, "omega", "z");
  vec(particle_col::kForce, "f", "z");
  vec("torque", "tq", "z");
  // Names already written (a 2D dump's own z or iz, kept by the reader as extras) are not
  // written twice: LAMMPS and granpipe refuse a header naming a column twice.
  std::set<std::string> written;
  for (std::size_t a = 0, b; a < names.size(); a = b + 1) {
    b = names.find(' ', a);
    if (b == std::string::npos) b = names.size();
    written.insert(names.substr(a, b - a));
  }
  for (const Column& c : t.columns()) {
    if (standard(c.name()) || written.count(c.name())) continue;
    if (c.components() == 1) {
      names += " " + c.name();
      cols.push_back({&c, -1});
    } else {
      for (int q = 0; q < c.components(); ++q) {
        names += " " + c.name() + "[" + std::to_string(q + 1) + "]";
        cols.push_back({&c, q});
      }
    }
  }
  s += names + "\n";
  auto value = [&](const Column& c, std::size_t r, int q) {
    const std::size_t k = r * c.components() + (q < 0 ? 0 : q);
    switch (c.dtype()) {
      case DType::kFloat64:
        put(s, c.values<double>()[k]);
        break;
      case DType::kInt32:
        put(s, static_cast<std::int64_t>(c.values<std::int32_t>()[k]));
        break;
      case DType::kInt64:
        put(s, c.values<std::int64_t>()[k]);
        break;
      case DType::kUInt8:
        put(s, static_cast<std::int64_t>(c.values<std::uint8_t>()[k]));
        break;
    }
  };
  for (std::size_t r = 0; r < n; ++r) {
    put(s, id.values<std::int64_t>()[r]);
    s += ' ';
    if (type)
      value(*type, r, -1);
    else
      s += '1';
    std::size_t next = 0;
    // type and radius come before x, the rest after the image flags.
    for (; next < cols.size() && cols[next].c->name() == particle_col::kRadius; ++next) {
      s += ' ';
      value(*cols[next].c, r, cols[next].component);
    }
    for (int q = 0; q < 3; ++q) {
      s += ' ';
      put(s, xw[r * 3 + q]);
    }
    for (int q = 0; q < 3; ++q) {
      s += ' ';
      put(s, img[r * 3 + q]);
    }
    for (; next < cols.size(); ++next) {
      s += ' ';
      value(*cols[next].c, r, cols[next].component);
    }
    s += '\n';
  }
  write_all(atoms_, s, atoms_path_);

  if (!contacts_) return;
  if (!f.contacts)
    throw InputError("frame " + std::to_string(f.info.index) +
                     " has no contact table, but a contact dump is being written");
  const Table& ct = *f.contacts;
  const std::size_t m = ct.rows();
  std::string c = head + "ITEM: NUMBER OF ENTRIES\n";
  put(c, static_cast<std::int64_t>(m));
  c += "\n";
  put_box(c, box);
  const Column* force = ct.find(contact_col::kForce);
  const Column* point = ct.find(contact_col::kPoint);
  const Column* overlap = ct.find("overlap");
  c += "ITEM: ENTRIES id1 id2";
  // Three components in 2D too (z = 0), as LAMMPS's dimension 2 writes: one contact_columns
  // map reads both.
  if (force) c += " fx fy fz";
  if (point) c += " px py pz";
  if (overlap) c += " overlap";
  c += "\n";
  const auto ci = ct.column(contact_col::kI).values<std::int64_t>();
  const auto cj = ct.column(contact_col::kJ).values<std::int64_t>();
  const auto ids = id.values<std::int64_t>();
  for (std::size_t k = 0; k < m; ++k) {
    put(c, ids[ci[k]]);
    c += ' ';
    put(c, ids[cj[k]]);
    if (force)
      for (int q = 0; q < 3; ++q) {
        c += ' ';
        put(c, q < d ? -force->values<double>()[k * d + q] : 0.0);  // on id1: -(i's on j)
      }
    if (point)
      for (int q = 0; q < 3; ++q) {
        c += ' ';
        put(c, q < d ? point->values<double>()[k * d + q] : 0.0);
      }
    if (overlap) {
      c += ' ';
      put(c, overlap->values<double>()[k]);
    }
    c += '\n';
  }
  write_all(contacts_, c, contacts_path_);
}

}  // namespace granpipe::io
