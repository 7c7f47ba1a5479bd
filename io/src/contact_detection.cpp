#include "granpipe_io/contact_detection.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace granpipe::io {

namespace {

template <int D>
Table detect(const Table& particles, const Cell& cell, double tol) {
  using Vec = Eigen::Matrix<double, D, 1>;
  using IVec = Eigen::Matrix<int, D, 1>;
  const std::size_t n = particles.rows();
  const auto rad = particles.column(particle_col::kRadius).values<double>();
  const auto pos = particles.column(particle_col::kPosition).values<double>();
  const Eigen::Matrix<double, D, D> h = cell.h().topLeftCorner<D, D>();
  const Eigen::Matrix<double, D, D> hinv = cell.h_inverse().topLeftCorner<D, D>();
  double rmax = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!(rad[k] >= 0)) {
      const Column* id = particles.find(particle_col::kId);
      throw InputError("contact detection: particle " +
                       (id ? "id " + std::to_string(id->values<std::int64_t>()[k])
                           : "row " + std::to_string(k)) +
                       " has radius " + std::to_string(rad[k]) + " (negative or NaN)");
    }
    rmax = std::max(rmax, rad[k]);
  }
  const double reach = 2 * rmax + tol;

  // Fractional coordinates wrapped into [0,1) on periodic axes; remember the wrap.
  std::vector<Vec> s(n);
  std::vector<IVec> wrap(n);
  Vec lo = Vec::Constant(0), hi = Vec::Constant(1);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec x = Eigen::Map<const Vec>(pos.data() + k * D);
    s[k] = hinv * (x - cell.origin().head<D>());
    for (int a = 0; a < D; ++a) {
      wrap[k][a] = cell.periodic(a) ? static_cast<int>(std::floor(s[k][a])) : 0;
      s[k][a] -= wrap[k][a];
      if (!cell.periodic(a)) {
        lo[a] = std::min(lo[a], s[k][a]);
        hi[a] = std::max(hi[a], s[k][a]);
      }
    }
  }
  // Bins per axis: the cell's width across each axis (volume / area of the opposite face)
  // divided by the reach; a periodic axis narrower than 3 reaches gets a wider stencil.
  IVec nb, stencil;
  for (int a = 0; a < D; ++a) {
    const double width = 1.0 / hinv.row(a).norm();  // distance between the faces across axis a
    const double span = (hi[a] - lo[a]) * width;
    nb[a] = std::max(1, static_cast<int>(std::min(span / std::max(reach, 1e-300), 2e5)));
    if (n < 2) nb[a] = 1;
    const double bin_width = span / nb[a];
    stencil[a] = std::max(1, static_cast<int>(std::ceil(reach / std::max(bin_width, 1e-300))));
    if (!cell.periodic(a)) stencil[a] = std::min(stencil[a], nb[a]);
  }
  auto bin_of = [&](const Vec& f) {
    IVec b;
    for (int a = 0; a < D; ++a)
      b[a] = std::clamp(static_cast<int>((f[a] - lo[a]) / (hi[a] - lo[a]) * nb[a]), 0, nb[a] - 1);
    return b;
  };
  std::size_t nbins = 1;
  for (int a = 0; a < D; ++a) nbins *= static_cast<std::size_t>(nb[a]);
  auto flat = [&](const IVec& b) {
    std::size_t f = 0;
    for (int a = D - 1; a >= 0; --a) f = f * nb[a] + b[a];
    return f;
  };
  std::vector<std::size_t> start(nbins + 1, 0), order(n);
  std::vector<IVec> bins(n);
  for (std::size_t k = 0; k < n; ++k) {
    bins[k] = bin_of(s[k]);
    ++start[flat(bins[k]) + 1];
  }
  for (std::size_t b = 0; b < nbins; ++b) start[b + 1] += start[b];
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < n; ++k) order[fill[flat(bins[k])]++] = k;
  }

  // The particles in bin order, so that a bin's are contiguous in memory: a particle's
  // candidates are then a few short runs, not scattered reads.
  std::vector<Vec> sb(n);
  std::vector<double> rb(n);
  for (std::size_t q = 0; q < n; ++q) {
    sb[q] = s[order[q]];
    rb[q] = rad[order[q]];
  }
  struct Hit {
    std::int64_t j;
    IVec shift;
    double overlap;
  };
  std::vector<std::int64_t> ci, cj;
  std::vector<IVec> cs;
  std::vector<double> ov;
  std::vector<Hit> hits;
  // A packing has n z / 2 contacts: this covers a coordination z up to 6 in 2D and 8 in
  // 3D. Growing from empty would copy (and, where page faults are dear, fault in) the lists
  // several times over.
  const std::size_t expect = n * (D == 2 ? 3 : 4);
  ci.reserve(expect);
  cj.reserve(expect);
  cs.reserve(expect);
  ov.reserve(expect);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec xi = h * s[k];
    hits.clear();
    for (IVec o = -stencil;;) {
      // Target bin and the periodic shift needed to reach it.
      IVec tb, shift = IVec::Zero();
      bool ok = true;
      for (int a = 0; a < D; ++a) {
        int t = bins[k][a] + o[a];
        if (cell.periodic(a)) {
          shift[a] = static_cast<int>(std::floor(static_cast<double>(t) / nb[a]));
          t -= shift[a] * nb[a];
        } else if (t < 0 || t >= nb[a]) {
          ok = false;
        }
        tb[a] = t;
      }
      const bool own_image_kept = [&] {  // of the pair (shift, -shift), the positive one
        int a = 0;
        while (a < D && shift[a] == 0) ++a;
        return a < D && shift[a] > 0;
      }();
      const std::size_t fb = ok ? flat(tb) : 0;
      const Vec sh = shift.template cast<double>();
      for (std::size_t q = ok ? start[fb] : 0, qe = ok ? start[fb + 1] : 0; q < qe; ++q) {
        const std::size_t j = order[q];
        if (j < k || (j == k && !own_image_kept)) continue;
        const Vec d = h * (sb[q] + sh) - xi;
        // A squared prefilter, loose by 1e-9, spares the square root of most candidates; the
        // decision itself is the exact one below.
        const double r = rad[k] + rb[q] + tol;
        if (d.squaredNorm() > r * r * (1 + 1e-9)) continue;
        const double gap = d.norm() - rad[k] - rb[q];
        if (gap < tol) hits.push_back({static_cast<std::int64_t>(j), shift, -gap});
      }
      // Next stencil offset, odometer style.
      int a = 0;
      while (a < D && o[a] == stencil[a]) {
        o[a] = -stencil[a];
        ++a;
      }
      if (a == D) break;
      ++o[a];
    }
    // Each particle's contacts by partner and image: the table's order does not depend on
    // the binning.
    std::sort(hits.begin(), hits.end(), [](const Hit& x, const Hit& y) {
      if (x.j != y.j) return x.j < y.j;
      return std::lexicographical_compare(x.shift.data(), x.shift.data() + D, y.shift.data(),
                                          y.shift.data() + D);
    });
    for (const Hit& hit : hits) {
      ci.push_back(static_cast<std::int64_t>(k));
      cj.push_back(hit.j);
      cs.push_back(hit.shift + wrap[k] -
                   wrap[static_cast<std::size_t>(hit.j)]);  // stored positions
      ov.push_back(hit.overlap);
    }
  }
  Table t(RowKind::kContact, ci.size(), D);
  auto ti = t.add_values<std::int64_t>(contact_col::kI);
  auto tj = t.add_values<std::int64_t>(contact_col::kJ);
  auto ts = t.add_raw(contact_col::kShift, DType::kInt32, Shape::kVector, D).values<std::int32_t>();
  auto to = t.add_values<double>("overlap");
  for (std::size_t k = 0; k < ci.size(); ++k) {
    ti[k] = ci[k];
    tj[k] = cj[k];
    to[k] = ov[k];
    for (int a = 0; a < D; ++a) ts[k * D + a] = cs[k][a];
  }
  return t;
}

}  // namespace

Table detect_contacts(const Table& particles, const Cell& cell, double tolerance) {
  if (!(tolerance >= 0)) throw InputError("contact detection: tolerance must be >= 0");
  return cell.dim() == 2 ? detect<2>(particles, cell, tolerance)
                         : detect<3>(particles, cell, tolerance);
}

}  // namespace granpipe::io
