#include "delaunay_cells.hpp"

#include "copy_code.hpp"
#include "power_test_2.hpp"

#include <granpipe/ports.hpp>
#include <granpipe/stats.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <malloc.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace granpipe::plugins {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

/// 2D triangulations of at least this many copies give their memory back (about 70 MB of
/// CGAL's triangulation and this plugin's lists: some 370 bytes a copy at 10⁶ disks).
constexpr std::size_t kTrimFromCopies2d = 200000;

/// The CGAL types of a regular triangulation in D dimensions; vertex info = its CopyCode.
template <int D>
struct Regular;
template <>
struct Regular<2> {
  // Epick with a static filter for the power test, which CGAL 5.5 has in 3D only
  // (power_test_2.hpp): the same triangles (listed in another order), a paper-size frame
  // 12.0 -> 9.9 ms.
  using K2 = EpickStaticPower2;
  using Vb =
      CGAL::Triangulation_vertex_base_with_info_2<std::uint64_t, K2,
                                                  CGAL::Regular_triangulation_vertex_base_2<K2>>;
  using Fb = CGAL::Regular_triangulation_face_base_2<K2>;
  using Tri = CGAL::Regular_triangulation_2<K2, CGAL::Triangulation_data_structure_2<Vb, Fb>>;
  using WP = K2::Weighted_point_2;
  static WP point(const Eigen::Vector2d& x, double w) { return WP(K::Point_2(x[0], x[1]), w); }
  static auto simplices(const Tri& t) { return t.finite_face_handles(); }
};
template <>
struct Regular<3> {
  using Vb =
      CGAL::Triangulation_vertex_base_with_info_3<std::uint64_t, K,
                                                  CGAL::Regular_triangulation_vertex_base_3<K>>;
  using Cb = CGAL::Regular_triangulation_cell_base_3<K>;
  using Tri = CGAL::Regular_triangulation_3<K, CGAL::Triangulation_data_structure_3<Vb, Cb>>;
  using WP = K::Weighted_point_3;
  static WP point(const Eigen::Vector3d& x, double w) {
    return WP(K::Point_3(x[0], x[1], x[2]), w);
  }
  static auto simplices(const Tri& t) { return t.finite_cell_handles(); }
};

/// f(codes, positions, weights) for each finite simplex of t, its corners as CGAL holds them
/// (the doubles inserted).
template <int D, class F>
void for_each_simplex(const typename Regular<D>::Tri& t, F&& f) {
  std::array<std::uint64_t, D + 1> code;
  std::array<Eigen::Matrix<double, D, 1>, D + 1> p;
  std::array<double, D + 1> w;
  for (auto s : Regular<D>::simplices(t)) {
    for (int i = 0; i <= D; ++i) {
      const auto vh = s->vertex(i);
      const auto& q = vh->point();
      const auto k = static_cast<std::size_t>(i);
      code[k] = vh->info();
      for (int a = 0; a < D; ++a) p[k][a] = q.point()[a];
      w[k] = q.weight();
    }
    f(code, p, w);
  }
}

/// The orthocentre (weighted circumcentre) c of a simplex and its squared radius
/// |c - x_0|^2 - w_0, from the linear system 2 E c' = b with E's rows e_i = x_{i+1} - x_0 and
/// b_i = |e_i|^2 - w_{i+1} + w_0, written relative to x_0 (no cancellation for positions far
/// from the origin). Solved by the adjugate, E^-1 = adj(E) / det E, whose columns are cross
/// products of the rows in 3D: a third of a pivoting LU's cost, for a check that runs on every
/// simplex of the triangulation. det E is the simplex's signed size times d!, never zero for a
/// simplex CGAL kept; a sliver's large or infinite centre fails the margin check either way.
template <int D>
std::pair<Eigen::Matrix<double, D, 1>, double> orthosphere(
    const std::array<Eigen::Matrix<double, D, 1>, D + 1>& x, const std::array<double, D + 1>& w) {
  using V = Eigen::Matrix<double, D, 1>;
  std::array<V, D> e;
  V b;
  for (int i = 0; i < D; ++i) {
    e[i] = x[i + 1] - x[0];
    b[i] = e[i].squaredNorm() - w[i + 1] + w[0];
  }
  V c;
  if constexpr (D == 2) {
    const double det = e[0][0] * e[1][1] - e[0][1] * e[1][0];
    c = (b[0] * V(e[1][1], -e[1][0]) + b[1] * V(-e[0][1], e[0][0])) / (2.0 * det);
  } else {
    const V a0 = e[1].cross(e[2]), a1 = e[2].cross(e[0]), a2 = e[0].cross(e[1]);
    c = (b[0] * a0 + b[1] * a1 + b[2] * a2) / (2.0 * e[0].dot(a0));
  }
  return {x[0] + c, c.squaredNorm() - w[0]};
}

/// A flag (x_i, m_ij, c_ijk, c_T) of a tetrahedron: corner i, edge ij, the face opposite l
/// (ijkl a permutation of 0123), signed by the permutation's parity. All 24, tabled once.
struct Flag {
  int i, j, l;
  double sign;
};
constexpr std::array<Flag, 24> flags_of_a_tetrahedron() {
  std::array<Flag, 24> f{};
  int n = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        if (j == i || k == i || k == j) continue;
        const int l = 6 - i - j - k;
        const int perm[4] = {i, j, k, l};
        int inversions = 0;
        for (int a = 0; a < 4; ++a)
          for (int b = a + 1; b < 4; ++b) inversions += perm[a] > perm[b];
        f[n++] = {i, j, l, inversions % 2 ? -1.0 : 1.0};
      }
  return f;
}
constexpr std::array<Flag, 24> kFlags = flags_of_a_tetrahedron();

/// Each corner's share of a positively oriented simplex in the corners' Laguerre (power)
/// cells, given its orthocentre cT. The simplex is cut into flag pieces (x_i, m_ij, c_T) in
/// 2D and (x_i, m_ij, c_ijk, c_T) in 3D, with m_ij the radical point on edge ij, c_ijk the
/// face's and c_T the simplex's orthocentre; signed by the flag's orientation, so pieces whose
/// orthocentres fall outside the simplex cancel. Summed over a tessellation they give every
/// particle's power-cell area (volume) exactly; the shares of one simplex sum to its size.
template <int D>
std::array<double, D + 1> laguerre_shares(const std::array<Eigen::Matrix<double, D, 1>, D + 1>& x,
                                          const std::array<double, D + 1>& w,
                                          const Eigen::Matrix<double, D, 1>& cT) {
  using V = Eigen::Matrix<double, D, 1>;
  // The radical point of edge ij: where the power distances to i and j are equal.
  auto radical = [&](int i, int j) {
    const V l = x[j] - x[i];
    return V(x[i] + (0.5 + (w[i] - w[j]) / (2.0 * l.squaredNorm())) * l);
  };
  std::array<double, D + 1> share{};
  if constexpr (D == 2) {
    auto cross = [](const V& a, const V& b) { return a[0] * b[1] - a[1] * b[0]; };
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3, k = (i + 2) % 3;  // counter-clockwise after i
      const V c = cT - x[i];
      share[i] = 0.5 * (cross(radical(i, j) - x[i], c) + cross(c, radical(i, k) - x[i]));
    }
  } else {
    // The 24 flags share 6 radical points and 4 face centres: each is computed once. A face's
    // orthocentre is x_i + a u + b v in its plane (u, v two edges from x_i), from the 2x2
    // Gram system, solved in closed form (its determinant is |u x v|^2 > 0 for a face of a
    // tetrahedron of positive volume).
    auto face_centre = [&](int i, int j, int k) {
      const V u = x[j] - x[i], v = x[k] - x[i];
      const double uu = u.dot(u), uv = u.dot(v), vv = v.dot(v);
      const double ru = 0.5 * (uu + w[i] - w[j]), rv = 0.5 * (vv + w[i] - w[k]);
      const double det = uu * vv - uv * uv;
      return V(x[i] + ((vv * ru - uv * rv) / det) * u + ((uu * rv - uv * ru) / det) * v);
    };
    std::array<std::array<V, 4>, 4> m;  // m[i][j] = m[j][i]: the radical point of edge ij
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) m[i][j] = m[j][i] = radical(i, j);
    std::array<V, 4> c;  // c[l]: the centre of the face opposite corner l
    for (int l = 0; l < 4; ++l) {
      const int i = l == 0 ? 1 : 0, j = l <= 1 ? 2 : 1, k = l <= 2 ? 3 : 2;
      c[l] = face_centre(i, j, k);
    }
    for (const Flag& f : kFlags) {
      Eigen::Matrix3d e;
      e.col(0) = m[f.i][f.j] - x[f.i];
      e.col(1) = c[f.l] - x[f.i];  // the face ijk is the one opposite l
      e.col(2) = cT - x[f.i];
      share[f.i] += f.sign * e.determinant() / 6.0;
    }
  }
  return share;
}

}  // namespace

MeasureSpec DelaunayCells::spec() {
  MeasureSpec s;
  s.id = "delaunay_cells";
  s.version = "1.0.0";
  s.author = "granpipe";
  s.summary = "Space cells (Bagi): the regular Delaunay triangles/tetrahedra of the particles";
  s.doc =
      "The regular (weighted, w = r^2) Delaunay triangulation of the particles (the attached "
      "ones when coordination is wired), by CGAL with exact predicates, in 2D and 3D. Periodic "
      "axes are handled with image copies within a margin that is checked for every kept "
      "simplex (its orthosphere must lie inside the copied region; otherwise the margin "
      "widens and the new copies are inserted), so triclinic and non-cubic cells work. Each "
      "periodic simplex is kept once. "
      "Same cell schema as void_cells (valence d+1, area = area or volume).";
  s.params = {{"weighted",
               ParamType::kBool,
               true,
               "",
               {},
               {},
               {},
               "true: weights r^2 (the radical / Laguerre dual, Bagi's cells); false: plain "
               "Delaunay of the centres"}};
  s.inputs = {
      {"particles",
       RowKind::kParticle,
       {ports::position(), ports::radius()},
       "the frame's particles"},
      ports::attached("triangulate the attached particles only (without it, all)"),
  };
  s.outputs = {
      {"cells",
       RowKind::kCell,
       {{"valence", DType::kInt32, Shape::kScalar, "", "corners: 3 (2D) or 4 (3D)"},
        {"area", DType::kFloat64, Shape::kScalar, "length^d", "area (2D) or volume (3D), > 0"},
        {"centroid", DType::kFloat64, Shape::kVector, "length", "wrapped into the cell"},
        {"first", DType::kInt64, Shape::kScalar, "", "the cell's first row in `vertices`"}},
       "one row per space cell"},
      {"vertices",
       RowKind::kVertex,
       {{"cell", DType::kInt64, Shape::kScalar, "", "row in `cells`"},
        {"particle", DType::kInt64, Shape::kScalar, "", "particle row"},
        {"image", DType::kInt32, Shape::kVector, "",
         "the corner is at x_particle + h image (stored positions)"},
        {"edge", DType::kInt64, Shape::kScalar, "", "-1: space-cell edges are not graph edges"}},
       "the corners of each cell, positively oriented (ccw in 2D), cells in order (CSR)"},
      {"particles",
       RowKind::kParticle,
       {{"laguerre_area", DType::kFloat64, Shape::kScalar, "length^d",
         "area (3D: volume) of the particle's Laguerre (power) cell, the dual of the weighted "
         "triangulation; 0 when hidden, NaN when not triangulated"}},
       "per particle, in the frame's particle order (particle_stress's area: laguerre)"},
      {"scalars",
       RowKind::kFrame,
       {{"cells", DType::kFloat64, Shape::kScalar, "", "space cells"},
        {"area_sum", DType::kFloat64, Shape::kScalar, "length^d", "sum of cell areas/volumes"},
        {"area_fraction", DType::kFloat64, Shape::kScalar, "1",
         "area_sum / cell volume (1 for a fully periodic cell)"},
        {"particles", DType::kFloat64, Shape::kScalar, "", "particles triangulated"},
        {"unused", DType::kFloat64, Shape::kScalar, "",
         "of those, particles that are no cell's corner (hidden by larger weights)"},
        {"margin", DType::kFloat64, Shape::kScalar, "1",
         "the image margin used, as a fraction of the cell (largest over the axes)"},
        {"copies", DType::kFloat64, Shape::kScalar, "", "points triangulated, images included"}},
       "per-frame statistics"},
  };
  s.figures = {
      {"area_fraction",
       FigureKind::kSeries,
       "scalars",
       {"area_fraction"},
       "strain",
       "Space cells: their area over the cell"},
      {"laguerre",
       FigureKind::kHistogram,
       "particles",
       {"laguerre_area"},
       "",
       "Laguerre cell size of the particles"},
  };
  s.polygons = {{"cells", "vertices"}};
  return s;
}

DelaunayCells::DelaunayCells(const ParamValues& params) : weighted_(params.get_bool("weighted")) {}

void DelaunayCells::compute(const FrameInfo& frame, const InputTables& inputs,
                            OutputTables& outputs) {
  with_dimension(frame.dim, [&](auto d) { compute_d<d()>(frame, inputs, outputs); });
}

template <int D>
void DelaunayCells::compute_d(const FrameInfo& frame, const InputTables& inputs,
                              OutputTables& outputs) {
  using V = Eigen::Matrix<double, D, 1>;
  using IV = Eigen::Matrix<int, D, 1>;
  using R = Regular<D>;
  const Table& particles = inputs.get("particles");
  const std::size_t n = particles.rows();
  const auto x = particles.column("position").values<double>();
  const auto rad = particles.column("radius").values<double>();
  const Cell& cell = frame.cell;
  const Eigen::Matrix<double, D, D> h = cell.h().topLeftCorner<D, D>();
  const Eigen::Matrix<double, D, D> hinv = cell.h_inverse().topLeftCorner<D, D>();

  LargeVector<std::size_t> rows;
  if (const Table* c = inputs.find("coordination")) {
    if (c->rows() != n)
      throw InputError("delaunay_cells: the coordination table has " + std::to_string(c->rows()) +
                       " rows, the frame " + std::to_string(n));
    const auto att = c->column("attached").values<std::uint8_t>();
    for (std::size_t k = 0; k < n; ++k)
      if (att[k]) rows.push_back(k);
  } else {
    for (std::size_t k = 0; k < n; ++k) rows.push_back(k);
  }

  // Wrapped positions (x = xw + h n0) and the cell's heights along each axis.
  LargeVector<V> xw(rows.size());
  LargeVector<IV> n0(rows.size());
  double rmax = 0.0, rsum = 0.0;
  for (std::size_t a = 0; a < rows.size(); ++a) {
    xw[a] = Eigen::Map<const V>(x.data() + rows[a] * D);
    n0[a] = cell.wrap<D>(xw[a]);
    rmax = std::max(rmax, rad[rows[a]]);
    rsum += rad[rows[a]];
  }
  V height;
  for (int q = 0; q < D; ++q) height[q] = 1.0 / hinv.row(q).norm();
  const double rmean = rows.empty() ? 0.0 : rsum / static_cast<double>(rows.size());

  // Copies within the margin mu (fractional, per periodic axis), triangulated; every kept
  // simplex's orthosphere must clear the copied region, else the margin widens.
  // The first margin: in 3D 2 mean radii plus a diameter of the largest, which holds a dense
  // packing's orthospheres (a random jammed sphere packing needs 1.7 mean diameters), since
  // there the copies cost most (the margin's volume, about 6 mu of the cell's, and mu is
  // larger for the same count); in 2D, where they cost little, 6 mean radii, which also
  // holds a lattice with vacancies. When the check fails, the copies of the wider margin its
  // simplices asked for are inserted into the same triangulation: the regular triangulation
  // of a point set is unique (CGAL's symbolic perturbation does not depend on the order of
  // insertion), so this is the triangulation a fresh start would make, without a second one.
  V mu = V::Zero();
  for (int q = 0; q < D; ++q)
    if (cell.periodic(q))
      mu[q] = std::min(1.0, ((D == 2 ? 6.0 : 2.0) * rmean + 2.0 * rmax) / height[q]);
  using Code = CopyCode<D>;
  std::size_t copies = 0;                              // points triangulated, images included
  LargeVector<std::array<std::uint64_t, D + 1>> kept;  // the simplices' corners, as codes
  // The kept simplices' orthocentres, for the Laguerre shares: kept in 3D, where solving for
  // them again costs; in 2D recomputed there (16 bytes a triangle: 32 MiB at 10^6 disks).
  LargeVector<V> centres;
  typename R::Tri tri;
  V copied = V::Zero();  // the margin already copied (none before the first pass)
  bool valid = false;
  // Margins beyond 4 cells (9^d images) would mean a packing too sparse to tessellate.
  for (bool first = true; !valid && mu.maxCoeff() <= 4.0; first = false) {
    kept.clear();
    centres.clear();
    // One representative per periodic class: a 2D triangulation has at most two triangles a
    // vertex (exactly two on the torus, by Euler; fewer where a weighted point is hidden or
    // an axis walled), reserved so that the list does not hold its old and new buffers at
    // the peak. (In 3D the count varies with the packing; a reserve
    // of 7 a sphere raised the jittered lattice's peak by 10 MiB at 10^5: left to grow.)
    if constexpr (D == 2) kept.reserve(2 * rows.size() + 64);
    IV lim;
    for (int q = 0; q < D; ++q) lim[q] = cell.periodic(q) ? static_cast<int>(std::ceil(mu[q])) : 0;
    auto within = [&](const V& s, const IV& m, const V& margin) {
      bool inside = true;
      for (int q = 0; q < D; ++q)  // open axes keep every particle, wherever it is
        inside = inside && (!cell.periodic(q) ||
                            (s[q] + m[q] >= -margin[q] && s[q] + m[q] < 1.0 + margin[q]));
      return inside;
    };
    LargeVector<std::pair<typename R::WP, std::uint64_t>> pts;
    for (std::size_t a = 0; a < rows.size(); ++a) {
      const V s = hinv * (xw[a] - cell.origin().head<D>());
      IV m = -lim;
      while (true) {
        if (within(s, m, mu) && (first || !within(s, m, copied))) {
          const V p = xw[a] + h * m.template cast<double>();
          const double w = weighted_ ? rad[rows[a]] * rad[rows[a]] : 0.0;
          pts.emplace_back(R::point(p, w), Code::encode(a, m));
          ++copies;
        }
        int q = 0;  // the next image, odometer-style
        for (; q < D; ++q) {
          if (++m[q] <= lim[q]) break;
          m[q] = -lim[q];
        }
        if (q == D) break;
      }
    }
    tri.insert(pts.begin(), pts.end());
    LargeVector<std::pair<typename R::WP, std::uint64_t>>().swap(pts);  // 32 bytes a copy
    copied = mu;
    valid = true;
    double needed = 0;  // the largest margin a kept simplex asks for, as a fraction
    for_each_simplex<D>(
        tri, [&](const std::array<std::uint64_t, D + 1>& v, const std::array<V, D + 1>& p,
                 const std::array<double, D + 1>& w) {
          // One representative per periodic class: the simplex whose lexicographically smallest
          // corner (row, image) is an original (image 0). Translations keep that order.
          if (!Code::original(*std::min_element(v.begin(), v.end()))) return;
          const auto [centre, r2] = orthosphere<D>(p, w);
          // A missing copy q of weight <= rmax^2 could conflict only within sqrt(r2 + rmax^2).
          const double reach = std::sqrt(std::max(0.0, r2) + rmax * rmax) * 1.05;
          const V s = hinv * (centre - cell.origin().head<D>());
          for (int q = 0; q < D; ++q)
            if (cell.periodic(q)) {
              if (std::min(s[q] + mu[q], 1.0 + mu[q] - s[q]) * height[q] < reach ||
                  !std::isfinite(s[q]))
                valid = false;
              needed = std::max(needed, reach / height[q] - std::min(s[q], 1.0 - s[q]));
            }
          kept.push_back(v);
          if constexpr (D == 3) centres.push_back(centre);
        });
    // Only periodic axes can fail the check. The next margin grows by half at least, so the
    // loop ends, and to what the simplices asked for, so that one retry usually does.
    if (!valid)
      for (int q = 0; q < D; ++q)
        if (cell.periodic(q))
          mu[q] = std::max(1.5 * mu[q], std::isfinite(needed) ? 1.25 * needed : 4 * mu[q]);
  }
  // Freed before the outputs are made, and its memory given back to the system: the outputs'
  // large tables are mapped afresh rather than taken from the freed heap, and the freed heap
  // would otherwise stay resident through the nodes after this one (at 10^5 spheres 146 MiB
  // with the trim, 242 without; at 10^6 disks the run's peak 1,490 MB with it, 1,593 without
  // (2026-12-24), bench/README.md). A small 2D triangulation is kept in the heap: there the trim
  // cost 25% of a frame (20 -> 25 ms at 10^4 disks) for memory that does not matter.
  const bool trim = D == 3 || copies >= kTrimFromCopies2d;
  tri.clear();
  if (trim) malloc_trim(0);
  if (!valid)
    throw ComputeError(
        "delaunay_cells: the periodic triangulation did not settle with image "
        "margins up to " +
        std::to_string(mu.maxCoeff()) +
        " cells; the packing is too sparse for "
        "a space-cell tessellation");

  // Outputs, each simplex positively oriented.
  const std::size_t cells = kept.size();
  Table ct(RowKind::kCell, cells, D);
  auto o_val = ct.add_values<std::int32_t>("valence");
  auto o_area = ct.add_values<double>("area");
  auto o_cen = ct.add_values<double>("centroid", Shape::kVector);
  auto o_first = ct.add_values<std::int64_t>("first");
  Table vt(RowKind::kVertex, cells * (D + 1), D);
  auto o_cell = vt.add_values<std::int64_t>("cell");
  auto o_part = vt.add_values<std::int64_t>("particle");
  auto o_img = vt.add_raw("image", DType::kInt32, Shape::kVector, D).values<std::int32_t>();
  auto o_edge = vt.add_values<std::int64_t>("edge");
  LargeVector<std::uint8_t> used(rows.size(), 0);
  LargeVector<double> laguerre(rows.size(), 0.0);
  double area_sum = 0.0;
  double factorial = D == 2 ? 2.0 : 6.0;
  for (std::size_t i = 0; i < cells; ++i) {
    const auto& v = kept[i];
    std::array<std::size_t, D + 1> a;  // the corners' rows among the triangulated
    std::array<IV, D + 1> m;           // and images
    std::array<V, D + 1> p;
    for (int k = 0; k <= D; ++k) {
      a[k] = Code::row(v[k]);
      m[k] = Code::image(v[k]);
      p[k] = xw[a[k]] + h * m[k].template cast<double>();
    }
    Eigen::Matrix<double, D, D> e;
    for (int k = 0; k < D; ++k) e.col(k) = p[k + 1] - p[0];
    double vol = e.determinant() / factorial;
    if (vol < 0) {
      std::swap(a[1], a[2]);
      std::swap(m[1], m[2]);
      std::swap(p[1], p[2]);
      vol = -vol;
    }
    std::array<double, D + 1> wk;
    for (int k = 0; k <= D; ++k) {
      const double rk = rad[rows[a[k]]];
      wk[k] = weighted_ ? rk * rk : 0.0;
    }
    const auto share = laguerre_shares<D>(p, wk, D == 3 ? centres[i] : orthosphere<D>(p, wk).first);
    for (int k = 0; k <= D; ++k) laguerre[a[k]] += share[k];
    V c = V::Zero();
    for (int k = 0; k <= D; ++k) c += p[k] - p[0];
    c = p[0] + c / (D + 1.0);
    cell.wrap<D>(c);
    o_val[i] = D + 1;
    o_area[i] = vol;
    for (int q = 0; q < D; ++q) o_cen[i * D + q] = c[q];
    o_first[i] = static_cast<std::int64_t>(i * (D + 1));
    area_sum += vol;
    for (int k = 0; k <= D; ++k) {
      const std::size_t r = i * (D + 1) + k;
      used[a[k]] = 1;
      o_cell[r] = static_cast<std::int64_t>(i);
      o_part[r] = static_cast<std::int64_t>(rows[a[k]]);
      // The copy sits at xw + h m = x + h (m - n0).
      for (int q = 0; q < D; ++q) o_img[r * D + q] = m[k][q] - n0[a[k]][q];
      o_edge[r] = -1;
    }
  }
  std::int64_t unused = 0;
  for (auto u : used) unused += !u;
  Table pt(RowKind::kParticle, n, D);
  auto o_lag = pt.add_values<double>("laguerre_area");
  std::fill(o_lag.begin(), o_lag.end(), stats::kNaN);
  for (std::size_t a = 0; a < rows.size(); ++a) o_lag[rows[a]] = laguerre[a];
  outputs.set("cells", std::move(ct));
  outputs.set("vertices", std::move(vt));
  outputs.set("particles", std::move(pt));
  outputs.set("scalars", make_frame_scalars({
                             {"cells", static_cast<double>(cells)},
                             {"area_sum", area_sum},
                             {"area_fraction", area_sum / cell.volume()},
                             {"particles", static_cast<double>(rows.size())},
                             {"unused", static_cast<double>(unused)},
                             {"margin", mu.maxCoeff()},
                             {"copies", static_cast<double>(copies)},
                         }));
}

}  // namespace granpipe::plugins
