#include "granpipe_io/lammps_data.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "granpipe/error.hpp"

namespace granpipe::io {

namespace {

/// The words of a line, without its comment ("# ..."); the comment apart.
struct Line {
  std::vector<std::string> words;
  std::string comment;
  std::int64_t number = 0;
};

Line split(const std::string& text, std::int64_t number) {
  Line l;
  l.number = number;
  const auto hash = text.find('#');
  std::istringstream in(text.substr(0, hash));
  for (std::string w; in >> w;) l.words.push_back(w);
  if (hash != std::string::npos) {
    l.comment = text.substr(hash + 1);
    const auto b = l.comment.find_first_not_of(" \t\r");
    l.comment = b == std::string::npos ? "" : l.comment.substr(b);
    const auto e = l.comment.find_last_not_of(" \t\r");
    if (e != std::string::npos) l.comment.resize(e + 1);
  }
  return l;
}

/// The data file's sections granpipe knows (the rest are skipped by their line counts).
bool is_section(const Line& l) {
  static const char* names[] = {"Atoms",     "Velocities",  "Masses",       "Bonds", "Angles",
                                "Dihedrals", "Impropers",   "Ellipsoids",   "Lines", "Triangles",
                                "Bodies",    "Pair Coeffs", "PairIJ Coeffs"};
  if (l.words.empty()) return false;
  std::string joined = l.words[0];
  if (l.words.size() > 1) joined += " " + l.words[1];
  for (const char* n : names)
    if (l.words[0] == n || joined == n) return true;
  return false;
}

class Reader {
 public:
  Reader(const std::filesystem::path& path, int dim) : path_(path.string()), dim_(dim) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileIOError(path_, "cannot open the data file");
    std::string text;
    for (std::int64_t n = 1; std::getline(in, text); ++n) lines_.push_back(split(text, n));
  }

  Frame read() {
    // The first line is a title, whatever it says.
    std::size_t k = 1;
    for (; k < lines_.size() && !is_section(lines_[k]); ++k) header(lines_[k]);
    if (!atoms_) fail(lines_.empty() ? 1 : lines_.back().number, "no 'N atoms' line in the header");
    for (int a = 0; a < 3; ++a)
      if (!bounds_[a])
        fail(lines_.empty() ? 1 : lines_.back().number,
             std::string("no '") + "xyz"[a] + "lo " + "xyz"[a] + "hi' line in the header");
    while (k < lines_.size()) {
      const Line& h = lines_[k];
      if (h.words.empty()) {
        ++k;
        continue;
      }
      if (!is_section(h)) fail(h.number, "expected a section name (Atoms, Velocities, ...)");
      const std::string name = h.words[0];
      k = skip_blank(k + 1);
      if (name == "Atoms")
        k = atoms(h, k);
      else if (name == "Velocities")
        k = velocities(k);
      else
        k = skip_section(k);
    }
    if (x_.empty()) fail(lines_.back().number, "no Atoms section");
    return frame();
  }

 private:
  [[noreturn]] void fail(std::int64_t line, const std::string& what) const {
    throw FileIOError(path_, what, line);
  }

  double number(const Line& l, std::size_t w, const char* field) const {
    if (w >= l.words.size()) fail(l.number, std::string("no ") + field);
    const std::string& s = l.words[w];
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !std::isfinite(v))
      fail(l.number, std::string(field) + ": '" + s + "' is not a finite number");
    return v;
  }
  std::int64_t integer(const Line& l, std::size_t w, const char* field) const {
    if (w >= l.words.size()) fail(l.number, std::string("no ") + field);
    const std::string& s = l.words[w];
    char* end = nullptr;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (end == s.c_str() || *end != '\0')
      fail(l.number, std::string(field) + ": '" + s + "' is not an integer");
    return v;
  }

  void header(const Line& l) {
    const auto& w = l.words;
    if (w.size() == 2 && w[1] == "atoms") {
      atoms_ = integer(l, 0, "the atom count");
      if (*atoms_ < 1) fail(l.number, "the atom count must be at least 1");
    } else if (w.size() == 4 && w[2].size() == 3 && w[3].size() == 3 && w[2][1] == 'l' &&
               w[3][1] == 'h' && w[2][0] == w[3][0] && (w[2][0] >= 'x' && w[2][0] <= 'z')) {
      const int a = w[2][0] - 'x';
      bounds_[a] = {number(l, 0, "the box's low bound"), number(l, 1, "the box's high bound")};
      if (!(bounds_[a]->second > bounds_[a]->first))
        fail(l.number, "the box's high bound must exceed its low bound");
    } else if (w.size() == 6 && w[3] == "xy" && w[4] == "xz" && w[5] == "yz") {
      tilt_ = {number(l, 0, "xy"), number(l, 1, "xz"), number(l, 2, "yz")};
      tilt_line_ = l.number;
    }
    // Other header lines (atom types, bonds, extra/atom ...) say nothing granpipe needs.
  }

  std::size_t skip_blank(std::size_t k) const {
    while (k < lines_.size() && lines_[k].words.empty()) ++k;
    return k;
  }
  std::size_t skip_section(std::size_t k) const {
    while (k < lines_.size() && !is_section(lines_[k])) ++k;
    return k;
  }

  std::size_t atoms(const Line& h, std::size_t k) {
    if (!h.comment.empty() && h.comment != "sphere" && h.comment != "granular")
      fail(h.number, "atom style '" + h.comment +
                         "': granpipe reads atom_style sphere (LIGGGHTS: sphere or granular), "
                         "whose rows are 'id type diameter density x y z [ix iy iz]'");
    const auto n = static_cast<std::size_t>(*atoms_);
    for (std::size_t r = 0; r < n; ++r, ++k) {
      if (k >= lines_.size() || lines_[k].words.empty() || is_section(lines_[k]))
        fail(k < lines_.size() ? lines_[k].number : lines_.back().number,
             "the Atoms section has " + std::to_string(r) + " rows, the header says " +
                 std::to_string(n) + " atoms");
      const Line& l = lines_[k];
      if (l.words.size() != 7 && l.words.size() != 10)
        fail(l.number,
             "an Atoms row of atom_style sphere has 7 columns (id type diameter "
             "density x y z) or 10 (with ix iy iz), this one " +
                 std::to_string(l.words.size()));
      const std::int64_t id = integer(l, 0, "id");
      if (!row_of_.emplace(id, id_.size()).second)
        fail(l.number, "atom id " + std::to_string(id) + " appears twice");
      id_.push_back(id);
      const double d = number(l, 2, "diameter");
      if (!(d > 0)) fail(l.number, "diameter must be positive (got " + l.words[2] + ")");
      radius_.push_back(0.5 * d);
      Eigen::Vector3d x(number(l, 4, "x"), number(l, 5, "y"), number(l, 6, "z"));
      if (l.words.size() == 10)
        image_.push_back({static_cast<int>(integer(l, 7, "ix")),
                          static_cast<int>(integer(l, 8, "iy")),
                          static_cast<int>(integer(l, 9, "iz"))});
      else
        image_.push_back(Eigen::Vector3i::Zero());
      if (dim_ == 2 && x[2] != 0.0)
        fail(l.number,
             "z = " + l.words[6] + " in a 2D packing (particles.dimension 2): every z must be 0");
      x_.push_back(x);
    }
    return k;
  }

  std::size_t velocities(std::size_t k) {
    if (!atoms_) fail(lines_[k].number, "Velocities before the header's atom count");
    v_.assign(static_cast<std::size_t>(*atoms_), Eigen::Vector3d::Zero());
    w_.assign(v_.size(), Eigen::Vector3d::Zero());
    for (std::size_t r = 0; r < v_.size(); ++r, ++k) {
      if (k >= lines_.size() || lines_[k].words.empty() || is_section(lines_[k]))
        fail(k < lines_.size() ? lines_[k].number : lines_.back().number,
             "the Velocities section has " + std::to_string(r) + " rows, the header says " +
                 std::to_string(v_.size()) + " atoms");
      const Line& l = lines_[k];
      if (l.words.size() != 7)
        fail(l.number,
             "a Velocities row of atom_style sphere has 7 columns (id vx vy vz wx wy "
             "wz), this one " +
                 std::to_string(l.words.size()));
      vel_ids_.push_back(integer(l, 0, "id"));
      v_[r] = {number(l, 1, "vx"), number(l, 2, "vy"), number(l, 3, "vz")};
      w_[r] = {number(l, 4, "wx"), number(l, 5, "wy"), number(l, 6, "wz")};
      vel_lines_.push_back(l.number);
    }
    return k;
  }

  Frame frame() const {
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    Eigen::Vector3d origin;
    for (int a = 0; a < 3; ++a) {
      h(a, a) = bounds_[a]->second - bounds_[a]->first;
      origin[a] = bounds_[a]->first;
    }
    h(0, 1) = tilt_[0];
    h(0, 2) = tilt_[1];
    h(1, 2) = tilt_[2];
    if (dim_ == 2 && (tilt_[1] != 0.0 || tilt_[2] != 0.0))
      fail(tilt_line_, "xz and yz tilts in a 2D packing: a 2D cell tilts in xy only");
    Frame f;
    f.info.dim = dim_;
    f.info.cell = Cell(dim_, h, origin, {true, true, dim_ == 3});
    const std::size_t n = id_.size();
    f.particles = Table(RowKind::kParticle, n, dim_);
    auto id = f.particles.add_values<std::int64_t>(particle_col::kId);
    auto r = f.particles.add_values<double>(particle_col::kRadius);
    auto x = f.particles.add_values<double>(particle_col::kPosition, Shape::kVector);
    for (std::size_t k = 0; k < n; ++k) {
      id[k] = id_[k];
      r[k] = radius_[k];
      const Eigen::Vector3d xu = x_[k] + h * image_[k].cast<double>();
      for (int a = 0; a < dim_; ++a) x[k * dim_ + a] = xu[a];
    }
    if (!v_.empty()) {
      auto v = f.particles.add_values<double>(particle_col::kVelocity, Shape::kVector);
      auto w = f.particles.add_values<double>(particle_col::kAngularVelocity, Shape::kAxial);
      const int wc = dim_ == 2 ? 1 : 3;
      for (std::size_t q = 0; q < vel_ids_.size(); ++q) {
        const auto it = row_of_.find(vel_ids_[q]);
        if (it == row_of_.end())
          fail(vel_lines_[q], "Velocities names atom id " + std::to_string(vel_ids_[q]) +
                                  ", which the Atoms section lacks");
        const std::size_t k = it->second;
        for (int a = 0; a < dim_; ++a) v[k * dim_ + a] = v_[q][a];
        if (wc == 1)
          w[k] = w_[q][2];
        else
          for (int a = 0; a < 3; ++a) w[k * 3 + a] = w_[q][a];
      }
    }
    return f;
  }

  std::string path_;
  int dim_;
  std::vector<Line> lines_;
  std::optional<std::int64_t> atoms_;
  std::optional<std::pair<double, double>> bounds_[3];
  std::array<double, 3> tilt_ = {0, 0, 0};
  std::int64_t tilt_line_ = 0;
  std::vector<std::int64_t> id_;
  std::unordered_map<std::int64_t, std::size_t> row_of_;
  std::vector<double> radius_;
  std::vector<Eigen::Vector3d> x_;
  std::vector<Eigen::Vector3i> image_;
  std::vector<std::int64_t> vel_ids_, vel_lines_;
  std::vector<Eigen::Vector3d> v_, w_;
};

}  // namespace

Frame read_lammps_data(const std::filesystem::path& path, int dimension) {
  if (dimension != 2 && dimension != 3)
    throw InputError("read_lammps_data: dimension must be 2 or 3");
  return Reader(path, dimension).read();
}

void write_lammps_data(const std::filesystem::path& path, const Frame& frame, double density) {
  const int d = frame.info.dim;
  const Cell& cell = frame.info.cell;
  const Eigen::Matrix3d& h = cell.h();
  if (h(1, 0) != 0.0 || h(2, 0) != 0.0 || h(2, 1) != 0.0)
    throw InputError(path.string() +
                     ": the cell is not upper triangular; LAMMPS holds a = (lx, 0, 0), b = (xy, "
                     "ly, 0), c = (xz, yz, lz)");
  const Table& t = frame.particles;
  const Column* rc = t.find(particle_col::kRadius);
  if (!rc) throw InputError(path.string() + ": the frame has no radius column");
  const auto id = t.column(particle_col::kId).values<std::int64_t>();
  const auto rad = rc->values<double>();
  const auto x = t.column(particle_col::kPosition).values<double>();
  const Column* vc = t.find(particle_col::kVelocity);
  const Column* wc = t.find(particle_col::kAngularVelocity);
  const std::filesystem::path tmp = path.string() + ".partial";
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(tmp.c_str(), "w"), &std::fclose);
  if (!f) throw FileIOError(tmp.string(), "cannot create the data file");
  std::FILE* o = f.get();
  const Eigen::Vector3d lo = cell.origin();
  const double zlo = d == 2 ? -0.5 : lo[2], zhi = d == 2 ? 0.5 : lo[2] + h(2, 2);
  std::fprintf(
      o, "LAMMPS data file written by granpipe (atom_style sphere)\n\n%zu atoms\n1 atom types\n\n",
      t.rows());
  std::fprintf(o, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n", lo[0],
               lo[0] + h(0, 0), lo[1], lo[1] + h(1, 1), zlo, zhi);
  if (h(0, 1) != 0.0 || (d == 3 && (h(0, 2) != 0.0 || h(1, 2) != 0.0)))
    std::fprintf(o, "%.17g %.17g %.17g xy xz yz\n", h(0, 1), d == 3 ? h(0, 2) : 0.0,
                 d == 3 ? h(1, 2) : 0.0);
  std::fprintf(o, "\nAtoms # sphere\n\n");
  for (std::size_t k = 0; k < t.rows(); ++k) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int a = 0; a < d; ++a) p[a] = x[k * d + a];
    Eigen::Vector3i image = Eigen::Vector3i::Zero();
    if (d == 2) {
      Eigen::Vector2d q = p.head<2>();
      image.head<2>() = cell.wrap<2>(q);
      p.head<2>() = q;
    } else {
      image = cell.wrap<3>(p);
    }
    std::fprintf(o, "%lld 1 %.17g %.17g %.17g %.17g %.17g %d %d %d\n",
                 static_cast<long long>(id[k]), 2 * rad[k], density, p[0], p[1], p[2], image[0],
                 image[1], image[2]);
  }
  std::fprintf(o, "\nVelocities\n\n");
  for (std::size_t k = 0; k < t.rows(); ++k) {
    double v[3] = {0, 0, 0}, w[3] = {0, 0, 0};
    for (int a = 0; vc && a < d; ++a) v[a] = vc->values<double>()[k * d + a];
    if (wc && wc->components() == 1) w[2] = wc->values<double>()[k];
    if (wc && wc->components() == 3)
      for (int a = 0; a < 3; ++a) w[a] = wc->values<double>()[k * 3 + a];
    std::fprintf(o, "%lld %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<long long>(id[k]),
                 v[0], v[1], v[2], w[0], w[1], w[2]);
  }
  const bool bad = std::fflush(o) != 0 || std::ferror(o);
  if (std::fclose(f.release()) != 0 || bad)
    throw FileIOError(tmp.string(), "could not write the data file");
  std::filesystem::rename(tmp, path);
}

}  // namespace granpipe::io
