// The H5MD writer and reader: round trips and bad input.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "granpipe_io/finite_difference_source.hpp"
#include "granpipe_io/h5md_reader.hpp"
#include "granpipe_io/h5md_writer.hpp"
#include "granpipe_io/kinematics.hpp"

using namespace granpipe;
using namespace granpipe::io;
namespace fs = std::filesystem;

namespace {

fs::path temp_path(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("granpipe_h5md_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}

/// A frame of n particles with ids `ids`, positions derived from id and frame, a tilted cell.
Frame make_frame(int dim, const std::vector<std::int64_t>& ids, std::int64_t step, bool tilt) {
  Frame f;
  f.info.step = step;
  f.info.time = 0.5 * step;
  f.info.dim = dim;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * 10.0;
  if (tilt) h(0, 1) = 2.5;
  f.info.cell = Cell(dim, h, Eigen::Vector3d(-1, -2, -3), {true, true, dim == 3});
  Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
  l(0, 1) = 1e-3 * step;
  f.info.cell_velocity_gradient = l;
  const size_t n = ids.size();
  f.particles = Table(RowKind::kParticle, n, dim);
  auto id = f.particles.add_values<std::int64_t>("id");
  auto r = f.particles.add_values<double>("radius");
  auto x = f.particles.add_values<double>("position", Shape::kVector);
  auto w = f.particles.add_values<double>("angular_velocity", Shape::kAxial);
  auto extra = f.particles.add_values<double>("c_stress", Shape::kTensor);
  for (size_t k = 0; k < n; ++k) {
    id[k] = ids[k];
    r[k] = 0.5 + 0.001 * ids[k];
    for (int q = 0; q < dim; ++q) x[k * dim + q] = ids[k] + 0.1 * q + 0.01 * step;
    for (size_t q = 0; q < w.size() / n; ++q) w[k * (w.size() / n) + q] = -ids[k];
    for (int q = 0; q < dim * dim; ++q) extra[k * dim * dim + q] = ids[k] * 100 + q;
  }
  if (n >= 2) {
    Table c(RowKind::kContact, n - 1, dim);
    auto ci = c.add_values<std::int64_t>("i");
    auto cj = c.add_values<std::int64_t>("j");
    auto cs = c.add_raw("shift", DType::kInt32, Shape::kVector, dim).values<std::int32_t>();
    auto cf = c.add_values<double>("force", Shape::kVector);
    for (size_t k = 0; k + 1 < n; ++k) {
      ci[k] = static_cast<std::int64_t>(k);
      cj[k] = static_cast<std::int64_t>(k + 1);
      cs[k * dim] = static_cast<int>(k % 2);
      for (int q = 0; q < dim; ++q) cf[k * dim + q] = ids[k] * 10 + q;
    }
    f.contacts = std::move(c);
  }
  return f;
}

}  // namespace

TEST(H5mdTest, RoundTripsTriclinic3DWithChangingCountsAndOrder) {
  const fs::path p = temp_path("rt3.h5");
  const std::vector<std::vector<std::int64_t>> frames = {
      {5, 9, 2, 7}, {9, 5, 7}, {2, 7, 9, 5, 11, 13}};
  {
    H5mdWriter w(p.string(), 3);
    for (size_t k = 0; k < frames.size(); ++k)
      w.append(make_frame(3, frames[k], static_cast<std::int64_t>(100 * k), true));
  }
  H5mdReader r(p.string());
  EXPECT_EQ(r.info().frames, 3);
  EXPECT_EQ(r.info().dim, 3);
  EXPECT_TRUE(r.info().has_contacts);
  EXPECT_TRUE(r.info().has_cell_velocity_gradient);
  for (size_t k = 0; k < frames.size(); ++k) {
    const Frame f = r.read(static_cast<std::int64_t>(k), {});
    const Frame e = make_frame(3, frames[k], static_cast<std::int64_t>(100 * k), true);
    EXPECT_EQ(f.info.step, e.info.step);
    EXPECT_DOUBLE_EQ(f.info.time, e.info.time);
    EXPECT_TRUE(f.info.cell.h().isApprox(e.info.cell.h()));
    EXPECT_TRUE(f.info.cell.origin().isApprox(e.info.cell.origin()));
    EXPECT_FALSE(f.info.cell.periodic(1) == false);
    EXPECT_TRUE(f.info.cell_velocity_gradient->isApprox(*e.info.cell_velocity_gradient));
    ASSERT_EQ(f.particles.rows(), frames[k].size());
    for (const char* col : {"id", "radius", "position", "angular_velocity", "c_stress"}) {
      const Column& a = f.particles.column(col);
      const Column& b = e.particles.column(col);
      ASSERT_EQ(a.size_bytes(), b.size_bytes()) << col;
      EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size_bytes())) << col;
    }
    EXPECT_EQ(f.particles.column("c_stress").shape(), Shape::kTensor);
    EXPECT_EQ(f.particles.column("angular_velocity").shape(), Shape::kAxial);
    ASSERT_TRUE(f.contacts);
    ASSERT_EQ(f.contacts->rows(), frames[k].size() - 1);
    for (const char* col : {"i", "j", "shift", "force"})
      EXPECT_EQ(0, std::memcmp(f.contacts->column(col).data(), e.contacts->column(col).data(),
                               e.contacts->column(col).size_bytes()))
          << col;
  }
}

TEST(H5mdTest, TwoDimensionalFramesAndColumnRequests) {
  const fs::path p = temp_path("rt2.h5");
  {
    H5mdWriter w(p.string(), 2);
    w.append(make_frame(2, {1, 2, 3}, 0, false));
  }
  H5mdReader r(p.string());
  EXPECT_EQ(r.info().dim, 2);
  ColumnRequest req;
  req.all = false;
  req.particle_columns = {"radius"};
  const Frame f = r.read(0, req);
  EXPECT_TRUE(f.particles.has("id"));
  EXPECT_TRUE(f.particles.has("radius"));
  EXPECT_FALSE(f.particles.has("position"));  // not asked for: not read
  EXPECT_FALSE(f.contacts);                   // not asked for
  EXPECT_FALSE(f.particles.has("angular_velocity"));
}

TEST(H5mdTest, EmptyAndSingleParticleFrames) {
  const fs::path p = temp_path("small.h5");
  {
    H5mdWriter w(p.string(), 2);
    w.append(make_frame(2, {}, 0, false));
    w.append(make_frame(2, {42}, 1, false));
  }
  H5mdReader r(p.string());
  EXPECT_EQ(r.read(0, {}).particles.rows(), 0u);
  const Frame f = r.read(1, {});
  EXPECT_EQ(f.particles.rows(), 1u);
  EXPECT_EQ(f.particles.column("id").values<std::int64_t>()[0], 42);
}

namespace {
std::string error_of(const fs::path& p) {
  try {
    H5mdReader r(p.string());
    for (std::int64_t k = 0; k < r.info().frames; ++k) r.read(k, {});
  } catch (const FileIOError& e) {
    return e.what();
  }
  return "";
}

/// Replaces the dataset at `path` by one of another shape holding `data`.
void replace_dataset(hid_t f, const char* path, hid_t type, const std::vector<hsize_t>& dims,
                     const void* data) {
  H5Ldelete(f, path, H5P_DEFAULT);
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t ds = H5Dcreate2(f, path, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(ds);
  H5Sclose(space);
}

void edit(const fs::path& p, const std::function<void(hid_t)>& f) {
  hid_t file = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  f(file);
  H5Fclose(file);
}
}  // namespace

TEST(H5mdTest, BadInputNamesFileElementAndFrame) {
  auto fresh = [](const std::string& name) {
    const fs::path p = temp_path(name);
    H5mdWriter w(p.string(), 2);
    w.append(make_frame(2, {1, 2, 3}, 0, false));
    w.append(make_frame(2, {1, 2, 3}, 10, false));
    return p;
  };
  // Not there.
  EXPECT_NE(error_of(temp_path("nope.h5")).find("cannot open file"), std::string::npos);
  // Not HDF5.
  const fs::path text = temp_path("text.h5");
  std::ofstream(text) << "hello";
  EXPECT_NE(error_of(text).find("not a readable HDF5 file"), std::string::npos);
  // Truncated to half its size.
  {
    const fs::path p = fresh("trunc.h5");
    fs::resize_file(p, fs::file_size(p) / 2);
    const std::string e = error_of(p);
    EXPECT_NE(e.find(p.string()), std::string::npos) << e;
  }
  // Missing position element.
  {
    const fs::path p = fresh("nopos.h5");
    edit(p, [](hid_t f) { H5Ldelete(f, "particles/all/position", H5P_DEFAULT); });
    EXPECT_NE(error_of(p).find("missing required element 'particles/all/position'"),
              std::string::npos);
  }
  // A 2-D step list (found by fuzz_h5md: H5Dread filled a buffer sized by its first extent,
  // a heap overflow under ASan).
  {
    const fs::path p = fresh("step2d.h5");
    const std::int64_t steps[6] = {0, 1, 2, 10, 11, 12};
    edit(p, [&](hid_t f) {
      replace_dataset(f, "particles/all/position/step", H5T_NATIVE_INT64, {2, 3}, steps);
    });
    const std::string e = error_of(p);
    EXPECT_NE(e.find("element 'particles/all/position': 'step' must be a scalar or 1-D (it has "
                     "rank 2)"),
              std::string::npos)
        << e;
  }
  // Box edges of 3 x 3 in a 2D file (found by fuzz_h5md: read into a buffer of 2 x 2, a
  // heap overflow under ASan).
  {
    const fs::path p = fresh("edges3x3.h5");
    const double h[18] = {10, 0, 0, 0, 10, 0, 0, 0, 1, 10, 0, 0, 0, 10, 0, 0, 0, 1};
    edit(p, [&](hid_t f) {
      replace_dataset(f, "particles/all/box/edges/value", H5T_NATIVE_DOUBLE, {2, 3, 3}, h);
    });
    const std::string e = error_of(p);
    EXPECT_NE(e.find("element 'particles/all/box/edges': a sample holds 9 values where 4 are "
                     "expected"),
              std::string::npos)
        << e;
  }
  // NaN coordinate in frame 1.
  {
    const fs::path p = fresh("nan.h5");
    edit(p, [](hid_t f) {
      hid_t ds = H5Dopen2(f, "particles/all/position/value", H5P_DEFAULT);
      hid_t space = H5Dget_space(ds);
      hsize_t start[3] = {1, 2, 1}, count[3] = {1, 1, 1};
      H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
      hid_t mem = H5Screate_simple(3, count, nullptr);
      const double nan = std::nan("");
      H5Dwrite(ds, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &nan);
      H5Sclose(mem);
      H5Sclose(space);
      H5Dclose(ds);
    });
    const std::string e = error_of(p);
    EXPECT_NE(e.find("(frame 1)"), std::string::npos) << e;
    EXPECT_NE(e.find("particle id 3"), std::string::npos) << e;
  }
  // Duplicate ids.
  {
    const fs::path p = fresh("dup.h5");
    edit(p, [](hid_t f) {
      hid_t ds = H5Dopen2(f, "particles/all/id/value", H5P_DEFAULT);
      std::int64_t ids[2][3] = {{1, 1, 3}, {1, 2, 3}};
      H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids);
      H5Dclose(ds);
    });
    const std::string e = error_of(p);
    EXPECT_NE(e.find("duplicate particle id 1"), std::string::npos) << e;
    EXPECT_NE(e.find("(frame 0)"), std::string::npos) << e;
  }
  // A contact naming a particle the frame lacks.
  {
    const fs::path p = fresh("badcontact.h5");
    edit(p, [](hid_t f) {
      hid_t ds = H5Dopen2(f, "connectivity/contacts/value", H5P_DEFAULT);
      std::int64_t pairs[2][2][2] = {{{1, 2}, {2, 99}}, {{1, 2}, {2, 3}}};
      H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, pairs);
      H5Dclose(ds);
    });
    const std::string e = error_of(p);
    EXPECT_NE(e.find("particle id 99"), std::string::npos) << e;
  }
  // Wrong dimension for the positions.
  {
    const fs::path p = fresh("dim.h5");
    edit(p, [](hid_t f) {
      hid_t box = H5Gopen2(f, "particles/all/box", H5P_DEFAULT);
      hid_t a = H5Aopen(box, "dimension", H5P_DEFAULT);
      const int three = 3;
      H5Awrite(a, H5T_NATIVE_INT, &three);
      H5Aclose(a);
      H5Gclose(box);
    });
    EXPECT_NE(error_of(p).find("value must have shape (frames, particles, 3)"), std::string::npos);
  }
}

// rates: finite_difference on an H5MD file of frame pairs (what granpipe simulate writes). A
// 2D cell shears and stretches homogeneously, h(t) = (I + L t) h0, and each particle moves
// affinely plus its own constant velocity c: x(t) = o + (I + L t)(X - o) + c t. The
// finite-difference velocity over a pair [t0, t1] is (x(t1) - x(t0)) / (t1 - t0) from that
// formula, which the reader must recover from stored positions, one of them wrapped into the
// cell so that it crosses the periodic boundary within the pair. The pair's cell change gives
// the mean field.
TEST(H5mdTest, FiniteDifferenceRatesOverFramePairs) {
  const fs::path p = temp_path("pairs.h5");
  Eigen::Matrix2d L;
  L << 2e-3, 1e-3, 0, -1e-3;
  const Eigen::Matrix2d h0 = Eigen::Matrix2d::Identity() * 10.0;
  const Eigen::Vector2d o(-1, -2);
  const std::vector<Eigen::Vector2d> X = {{0, 0}, {3, 4}, {8.9, 1}},
                                     c = {{1, 0}, {0, -2}, {3, 0.5}};
  auto state = [&](double t, int k) {
    return Eigen::Vector2d(o + (Eigen::Matrix2d::Identity() + L * t) * (X[k] - o) + c[k] * t);
  };
  auto frame = [&](std::int64_t step) {
    const double t = 0.01 * step;
    Frame f;
    f.info.step = step;
    f.info.time = t;
    f.info.dim = 2;
    Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
    h.topLeftCorner(2, 2) = (Eigen::Matrix2d::Identity() + L * t) * h0;
    f.info.cell = Cell(2, h, Eigen::Vector3d(o[0], o[1], 0), {true, true, true});
    Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
    l.topLeftCorner(2, 2) = L;  // instantaneous, not what the pair's change gives
    f.info.cell_velocity_gradient = l;
    f.particles = Table(RowKind::kParticle, 3, 2);
    auto id = f.particles.add_values<std::int64_t>("id");
    auto x = f.particles.add_values<double>("position", Shape::kVector);
    for (int k = 0; k < 3; ++k) {
      id[k] = 10 + k;
      Eigen::Vector2d xk = state(t, k);
      // Particle 12 is stored wrapped into the cell: it crosses x's boundary between steps.
      if (k == 2) f.info.cell.wrap<2>(xk);
      x[2 * k] = xk[0];
      x[2 * k + 1] = xk[1];
    }
    return f;
  };
  {
    H5mdWriter w(p.string(), 2);
    for (std::int64_t step : {0, 100, 1000, 1100, 1150}) w.append(frame(step));
  }
  FiniteDifferenceSource src(std::make_unique<H5mdReader>(p.string()), 100);
  ASSERT_EQ(src.info().frames, 2);  // 0 with 100, 1000 with 1100; 1150 has no partner
  EXPECT_NE(src.info().rates.find("finite differences of positions over 100 steps"),
            std::string::npos);
  for (std::int64_t k = 0; k < 2; ++k) {
    const Frame f = src.read(k, {});
    const double t0 = 0.01 * f.info.step, t1 = t0 + 1.0;
    EXPECT_EQ(f.info.step, k == 0 ? 0 : 1000);
    EXPECT_EQ(f.info.rates, RateSource::kFiniteDifference);
    EXPECT_EQ(f.info.rate_steps, 100);
    const auto v = f.particles.column("velocity").values<double>();
    for (int q = 0; q < 3; ++q) {
      Eigen::Vector2d want = (state(t1, q) - state(t0, q)) / (t1 - t0);
      if (q == 2) {
        // Stored wrapped, by n0 cells at t0: the copy in the cell is x - h(t) n0, which moves
        // with the cell's field, hdot n0 = L h0 n0 slower (the convention images follow).
        Eigen::Vector2d x0 = state(t0, q);
        Frame f0 = frame(f.info.step);
        const Eigen::Vector2i n0 = f0.info.cell.wrap<2>(x0);
        want -= L * h0 * n0.cast<double>();
        if (k == 1) {
          EXPECT_EQ(n0[0], 3);
        }
      }
      EXPECT_NEAR(v[2 * q], want[0], 1e-9) << "frame " << k << " particle " << q;
      EXPECT_NEAR(v[2 * q + 1], want[1], 1e-9) << "frame " << k << " particle " << q;
    }
    // The mean field over the pair: (h1 h0^-1 - I) / dt = L (I + L t0)^-1.
    const Eigen::Matrix2d want_L = L * (Eigen::Matrix2d::Identity() + L * t0).inverse();
    ASSERT_TRUE(f.info.mean_velocity_gradient);
    EXPECT_TRUE(f.info.mean_velocity_gradient->topLeftCorner(2, 2).isApprox(want_L, 1e-12));
    // Whatever columns are asked for: a measure that reads no velocity (rotation's spins
    // over |L|) still compares with the pair's change, not the frame's own instant (a
    // quasi-static run's frame at rest has next to no cell motion of its own).
    ColumnRequest positions;
    positions.all = false;
    positions.particle_columns = {"position"};
    const Frame g = src.read(k, positions);
    EXPECT_EQ(g.particles.find("velocity"), nullptr);
    ASSERT_TRUE(g.info.mean_velocity_gradient);
    EXPECT_TRUE(g.info.mean_velocity_gradient->topLeftCorner(2, 2).isApprox(want_L, 1e-12));
  }
  // Particles out of id order cannot be paired row by row: refused, naming the steps.
  const fs::path q = temp_path("pairs_unsorted.h5");
  {
    H5mdWriter w(q.string(), 2);
    for (std::int64_t step : {0, 100}) {
      Frame f = frame(step);
      auto id = f.particles.column("id").values<std::int64_t>();
      std::swap(id[0], id[2]);
      w.append(f);
    }
  }
  try {
    FiniteDifferenceSource unsorted(std::make_unique<H5mdReader>(q.string()), 100);
    unsorted.read(0, {});
    FAIL() << "unsorted ids were paired";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("(steps 0 and 100): finite differences need the "
                                         "particles in increasing id order"),
              std::string::npos)
        << e.what();
  }
  try {
    FiniteDifferenceSource none(std::make_unique<H5mdReader>(p.string()), 7);
    FAIL() << "no pair 7 steps apart, yet accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "no frame has such a partner; the file's steps: 0 100 1000 1100 1150"),
              std::string::npos)
        << e.what();
  }
}

// Accumulated rotations (granpipe simulate's `rotation` column): a frame's angular velocity
// under rates: finite_difference is their change over the pair / dt, in 2D (one component)
// and 3D (three), whatever the frame's own angular_velocity (a quasi-static run's frames at
// rest have next to none); a request for positions alone reads no rotation; a rotation
// column of the wrong width is refused, naming the steps.
TEST(H5mdTest, FiniteDifferenceSpinsFromAccumulatedRotations) {
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    const int c = dim == 2 ? 1 : 3;
    const fs::path p = temp_path("spins" + std::to_string(dim) + ".h5");
    // Particle k spins at omega_k(t) = a_k + b_k t: its rotation is a_k t + b_k t^2 / 2.
    auto rotation = [&](double t, int k, int q) {
      const double a = 0.3 * (k + 1) - 0.1 * q, b = -0.05 * (q + 1) + 0.02 * k;
      return a * t + 0.5 * b * t * t + 1e3 * (k + 1);  // a large offset from earlier turns
    };
    auto frame = [&](std::int64_t step) {
      const double t = 0.01 * static_cast<double>(step);
      Frame f;
      f.info.step = step;
      f.info.time = t;
      f.info.dim = dim;
      f.info.cell = Cell(dim, Eigen::Matrix3d::Identity() * 10.0, Eigen::Vector3d::Zero(),
                         {true, true, true});
      f.particles = Table(RowKind::kParticle, 2, dim);
      auto id = f.particles.add_values<std::int64_t>("id");
      auto x = f.particles.add_values<double>("position", Shape::kVector);
      auto w = f.particles.add_values<double>("angular_velocity", Shape::kAxial);
      auto r = f.particles.add_values<double>("rotation", Shape::kAxial);
      for (int k = 0; k < 2; ++k) {
        id[k] = 5 + k;
        for (int a = 0; a < dim; ++a) x[k * dim + a] = 1.0 + 3 * k + a;
        for (int q = 0; q < c; ++q) {
          w[k * c + q] = 0;  // at rest
          r[k * c + q] = rotation(t, k, q);
        }
      }
      return f;
    };
    {
      H5mdWriter w(p.string(), dim);
      for (std::int64_t step : {0, 100, 1000, 1100}) w.append(frame(step));
    }
    FiniteDifferenceSource src(std::make_unique<H5mdReader>(p.string()), 100);
    EXPECT_NE(src.info().rates.find("positions and accumulated rotations over 100 steps"),
              std::string::npos)
        << src.info().rates;
    for (std::int64_t k = 0; k < 2; ++k) {
      const Frame f = src.read(k, {});
      const double t0 = 0.01 * static_cast<double>(f.info.step), t1 = t0 + 1.0;
      const Column& wc = f.particles.column("angular_velocity");
      ASSERT_EQ(wc.components(), c);
      const auto w = wc.values<double>();
      for (int q = 0; q < 2; ++q)
        for (int a = 0; a < c; ++a)
          EXPECT_NEAR(w[q * c + a], (rotation(t1, q, a) - rotation(t0, q, a)) / (t1 - t0), 1e-9)
              << "frame " << k << " particle " << q << " component " << a;
    }
    ColumnRequest positions;
    positions.all = false;
    positions.particle_columns = {"position"};
    EXPECT_EQ(src.read(0, positions).particles.find("rotation"), nullptr);
  }
  // A 2D trajectory whose rotation has two components: refused.
  const fs::path q = temp_path("spins_bad.h5");
  {
    H5mdWriter w(q.string(), 2);
    for (std::int64_t step : {0, 100}) {
      Frame f;
      f.info.step = step;
      f.info.time = 0.01 * static_cast<double>(step);
      f.info.dim = 2;
      f.info.cell =
          Cell(2, Eigen::Matrix3d::Identity() * 10.0, Eigen::Vector3d::Zero(), {true, true, true});
      f.particles = Table(RowKind::kParticle, 1, 2);
      f.particles.add_values<std::int64_t>("id")[0] = 1;
      f.particles.add_values<double>("position", Shape::kVector)[0] = 1;
      f.particles.add_raw("rotation", DType::kFloat64, Shape::kVector, 2);
      w.append(f);
    }
  }
  try {
    FiniteDifferenceSource bad(std::make_unique<H5mdReader>(q.string()), 100);
    bad.read(0, {});
    FAIL() << "a 2-component rotation in 2D was differenced";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("spins_bad.h5 (frame 0): element "
                                         "'particles/all/rotation': rows have 2 components, "
                                         "expected 1 (axial in 2D)"),
              std::string::npos)
        << e.what();
  }
  // From tables of another source: the width checked by the difference itself.
  Table now(RowKind::kParticle, 1, 2), later(RowKind::kParticle, 1, 2);
  now.add_values<std::int64_t>("id")[0] = 1;
  later.add_values<std::int64_t>("id")[0] = 1;
  now.add_values<double>("rotation", Shape::kAxial)[0] = 0.5;
  later.add_raw("rotation", DType::kFloat64, Shape::kVector, 2);
  try {
    finite_difference_spin(now, later, 1.0, "pair");
    FAIL() << "a 2-component rotation in 2D was differenced";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pair: the rotation column has 2 components, a 2D "
                                         "spin 1"),
              std::string::npos)
        << e.what();
  }
  Table gone(RowKind::kParticle, 1, 2);
  gone.add_values<std::int64_t>("id")[0] = 2;
  gone.add_values<double>("rotation", Shape::kAxial)[0] = 0.5;
  try {
    finite_difference_spin(now, gone, 1.0, "pair");
    FAIL() << "a particle missing from the pair got a spin";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pair: particle 1 is missing from the paired state, so "
                                         "it has no finite-difference spin"),
              std::string::npos)
        << e.what();
  }
}

// The units module: the style a writer declares is what the reader says, every dimensioned
// element carries its H5MD unit string (variable-length, as MDAnalysis reads it), time too;
// a reduced style writes no `unit`, and an undeclared file no module.
TEST(H5mdTest, UnitStylesRoundTrip) {
  for (const std::string style : {"metal", "lj", ""}) {
    const fs::path p = temp_path("units_" + style + ".h5");
    {
      H5mdWriterOptions o;
      o.units = style;
      H5mdWriter w(p.string(), 2, o);
      w.append(make_frame(2, {1, 2, 3}, 0, false));
    }
    H5mdReader r(p.string());
    EXPECT_EQ(r.info().units, style);
    auto lock = hdf5_lock();
    H5Id file(H5Fopen(p.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    auto unit = [&](const std::string& ds) {
      H5Id d(H5Dopen2(file, ds.c_str(), H5P_DEFAULT));
      if (H5Aexists(d, "unit") > 0) {
        H5Id a(H5Aopen(d, "unit", H5P_DEFAULT));
        H5Id t(H5Aget_type(a));
        EXPECT_GT(H5Tis_variable_str(t), 0) << ds;
      }
      return read_attr_string(d, "unit");
    };
    EXPECT_EQ(h5_exists(file, "h5md/modules/units"), !style.empty()) << style;
    if (style == "metal") {
      EXPECT_EQ(unit("particles/all/position/value"), "Angstrom");
      EXPECT_EQ(unit("particles/all/position/time"), "ps");
      EXPECT_EQ(unit("particles/all/radius/value"), "Angstrom");
      EXPECT_EQ(unit("particles/all/box/edges/value"), "Angstrom");
      EXPECT_EQ(unit("particles/all/angular_velocity/value"), "ps-1");
      EXPECT_EQ(unit("connectivity/contacts_force/value"), "eV Angstrom-1");
      EXPECT_EQ(unit("observables/cell_velocity_gradient/value"), "ps-1");
      EXPECT_EQ(unit("particles/all/id/value"), "");        // a count has none
      EXPECT_EQ(unit("particles/all/c_stress/value"), "");  // nor does an unknown column
      EXPECT_EQ(unit("connectivity/contacts_shift/value"), "");
    } else {
      EXPECT_EQ(unit("particles/all/position/value"), "") << style;
      EXPECT_EQ(unit("particles/all/position/time"), "") << style;
    }
  }
  EXPECT_THROW(H5mdWriter(temp_path("units_bad.h5").string(), 2, {"a", "b", "", "Metal"}),
               InputError);
}
