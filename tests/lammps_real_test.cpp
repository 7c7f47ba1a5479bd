// Real LAMMPS output (made by tests/lammps/make_scenes.sh with Debian's lmp): granpipe's
// reading checked against LAMMPS's own numbers.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "../plugins/coordination/coordination.hpp"
#include "granpipe_io/lammps_source.hpp"

using namespace granpipe;
namespace {

const std::string kScenes = LAMMPS_SCENES_DIR;

io::LammpsSourceOptions options(const std::string& atoms, const std::string& contacts = "") {
  io::LammpsSourceOptions o;
  o.base_dir = kScenes;
  o.atoms = {atoms};
  if (!contacts.empty()) {
    o.contacts = {contacts};
    o.has_contact_columns = true;
    // compute pair/local dist fx fy fz p1 p2 p3: fx fy fz is the normal force on atom 1,
    // p1 p2 p3 the tangential part (granular pair styles).
    o.contact_columns.id1 = "c_ppl[1]";
    o.contact_columns.id2 = "c_ppl[2]";
    o.contact_columns.force = {"c_pl[2]+c_pl[5]", "c_pl[3]+c_pl[6]", "c_pl[4]+c_pl[7]"};
    o.contact_columns.force_on = "id1";
    o.contact_columns.overlap = "";
  }
  return o;
}

std::vector<int> contacts_per_particle(const Frame& f) {
  std::vector<int> n(f.particles.rows(), 0);
  const auto i = f.contacts->column("i").values<std::int64_t>();
  const auto j = f.contacts->column("j").values<std::int64_t>();
  for (std::size_t k = 0; k < i.size(); ++k) {
    ++n[i[k]];
    ++n[j[k]];
  }
  return n;
}

/// Per particle, the sum of the contact forces on it; granpipe's force is i's on j.
Eigen::MatrixXd force_sums(const Frame& f) {
  const int d = f.info.dim;
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(d, f.particles.rows());
  const auto i = f.contacts->column("i").values<std::int64_t>();
  const auto j = f.contacts->column("j").values<std::int64_t>();
  const auto F = f.contacts->column("force").values<double>();
  for (std::size_t k = 0; k < i.size(); ++k)
    for (int a = 0; a < d; ++a) {
      s(a, j[k]) += F[k * (F.size() / i.size()) + a];
      s(a, i[k]) -= F[k * (F.size() / i.size()) + a];
    }
  return s;
}

}  // namespace

TEST(LammpsRealTest, TwoDimensionalDumpIsDetectedAndCoordinationMatchesContactAtom) {
  auto src = io::open_lammps(options("gran2d.atoms.dump", "gran2d.contacts.dump"));
  EXPECT_EQ(src->info().dim, 2);
  EXPECT_EQ(src->info().frames, 6);
  ParamValues p;
  p.set("min_contacts", std::int64_t{1});
  plugins::Coordination coord(p);
  int checked = 0;
  for (std::int64_t k = 0; k < src->info().frames; ++k) {
    const Frame f = src->read(k, {});
    EXPECT_EQ(f.particles.column("position").components(), 2);
    const auto cn = f.particles.column("c_cn").values<double>();
    InputTables in;
    in.set("particles", &f.particles);
    in.set("contacts", &*f.contacts);
    OutputTables out;
    coord.compute(f.info, in, out);
    const auto n = out.find("particles")->column("n").values<std::int32_t>();
    for (std::size_t r = 0; r < n.size(); ++r) {
      ASSERT_EQ(n[r], static_cast<int>(cn[r])) << "frame " << k << " particle row " << r;
      checked += n[r];
    }
  }
  EXPECT_GT(checked, 500) << "the scene should have real contacts";
}

/// Contacts of each particle by brute force over all pairs and images (the reference).
std::vector<int> brute_force_contacts(const Frame& f) {
  const int d = f.info.dim;
  const auto x = f.particles.column("position").values<double>();
  const auto r = f.particles.column("radius").values<double>();
  const std::size_t n = r.size();
  std::vector<int> count(n, 0);
  const Eigen::MatrixXd h = f.info.cell.h().topLeftCorner(d, d);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      Eigen::VectorXd dx = Eigen::Map<const Eigen::VectorXd>(x.data() + b * d, d) -
                           Eigen::Map<const Eigen::VectorXd>(x.data() + a * d, d);
      Eigen::VectorXd s = f.info.cell.h_inverse().topLeftCorner(d, d) * dx;
      for (int q = 0; q < d; ++q) s[q] -= std::nearbyint(s[q]);
      if ((h * s).norm() < r[a] + r[b]) ++count[a], ++count[b];
    }
  return count;
}

// Uses the static phase: while fix deform is on, it remaps positions after the forces are
// computed, so forces that pair/local evaluates at dump time differ from the per-atom f.
TEST(LammpsRealTest, ContactForcesSumToTheAtomForces) {
  for (const char* scene : {"gran2d", "gran3d"}) {
    auto src = io::open_lammps(options(std::string(scene) + ".static.atoms.dump",
                                       std::string(scene) + ".static.contacts.dump"));
    int checked = 0;
    // From frame 1: frame 0 is written in the second run's setup, where this LAMMPS's
    // pair/local lists only a few of the contacts (contact/atom there is right).
    for (std::int64_t k = 1; k < src->info().frames; ++k) {
      const Frame f = src->read(k, {});
      const Eigen::MatrixXd sums = force_sums(f);
      ASSERT_EQ(contacts_per_particle(f), brute_force_contacts(f))
          << scene << ": pair/local lists every contact";
      const auto F = f.particles.column("force").values<double>();
      const int d = f.info.dim;
      double scale = 0;
      for (double x : F) scale = std::max(scale, std::abs(x));
      for (std::size_t r = 0; r < f.particles.rows(); ++r)
        for (int a = 0; a < d; ++a) {
          ASSERT_NEAR(sums(a, r), F[r * d + a], 1e-9 * scale)
              << scene << " frame " << k << " row " << r << " axis " << a;
          ++checked;
        }
    }
    EXPECT_GT(checked, 500);
  }
}

TEST(LammpsRealTest, TriclinicBoxMatchesLammpsThermo) {
  std::ifstream log(kScenes + "/gran3d_tri.log");
  std::string line;
  std::map<std::int64_t, std::array<double, 6>> thermo;
  bool in_table = false;
  while (std::getline(log, line)) {
    if (line.find("Step Lx Ly Lz Xy Xz Yz") != std::string::npos) {
      in_table = true;
      continue;
    }
    if (in_table) {
      std::istringstream ss(line);
      std::int64_t step;
      std::array<double, 6> v;
      if (!(ss >> step >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5])) {
        in_table = false;
        continue;
      }
      thermo[step] = v;
    }
  }
  ASSERT_GE(thermo.size(), 5u);
  auto src = io::open_lammps(options("gran3d.atoms.dump"));
  EXPECT_EQ(src->info().dim, 3);
  int matched = 0;
  for (std::int64_t k = 0; k < src->info().frames; ++k) {
    const FrameInfo fi = src->read_info(k);
    auto it = thermo.find(fi.step);
    if (it == thermo.end()) continue;
    const auto& t = it->second;
    const Eigen::Matrix3d& h = fi.cell.h();
    EXPECT_NEAR(h(0, 0), t[0], 1e-12) << fi.step;
    EXPECT_NEAR(h(1, 1), t[1], 1e-12);
    EXPECT_NEAR(h(2, 2), t[2], 1e-12);
    EXPECT_NEAR(h(0, 1), t[3], 1e-12);
    EXPECT_NEAR(h(0, 2), t[4], 1e-12);
    EXPECT_NEAR(h(1, 2), t[5], 1e-12);
    ++matched;
  }
  EXPECT_EQ(matched, static_cast<int>(src->info().frames));
}

TEST(LammpsRealTest, CoordinateConventionsAgree) {
  // 3D triclinic: x = origin + h xs (LAMMPS's own two columns), rows sorted by id although
  // LAMMPS wrote them unsorted.
  auto src = io::open_lammps(options("gran3d.atoms.dump"));
  const Frame f = src->read(src->info().frames - 1, {});
  const auto id = f.particles.column("id").values<std::int64_t>();
  for (std::size_t r = 1; r < id.size(); ++r) ASSERT_LT(id[r - 1], id[r]);
  const auto x = f.particles.column("position").values<double>();
  const auto xs = f.particles.column("xs").values<double>();
  const auto ys = f.particles.column("ys").values<double>();
  const auto zs = f.particles.column("zs").values<double>();
  for (std::size_t r = 0; r < id.size(); ++r) {
    const Eigen::Vector3d expect =
        f.info.cell.origin() + f.info.cell.h() * Eigen::Vector3d(xs[r], ys[r], zs[r]);
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(x[3 * r + a], expect[a], 1e-9);
  }
  // 2D: unwrapped xu = x + h image.
  auto s2 = io::open_lammps(options("gran2d.atoms.dump"));
  const Frame g = s2->read(5, {});
  const auto gx = g.particles.column("position").values<double>();
  const auto img = g.particles.column("image").values<std::int32_t>();
  const auto xu = g.particles.column("xu").values<double>();
  int crossed = 0;
  for (std::size_t r = 0; r < g.particles.rows(); ++r) {
    const double expect =
        gx[2 * r] + g.info.cell.h()(0, 0) * img[2 * r] + g.info.cell.h()(0, 1) * img[2 * r + 1];
    ASSERT_NEAR(xu[r], expect, 1e-9);
    crossed += img[2 * r] != 0;
  }
  // dump atom (scaled, %g): the same positions to its 6 digits.
  auto s3 = io::open_lammps(options("gran2d.atom_style.dump"));
  EXPECT_EQ(s3->info().dim, 2);
  const Frame a = s3->read(5, {});
  const auto ax = a.particles.column("position").values<double>();
  ASSERT_EQ(a.particles.rows(), g.particles.rows());
  for (std::size_t k = 0; k < ax.size(); ++k)
    ASSERT_NEAR(ax[k], gx[k], 2e-5 * g.info.cell.h()(0, 0));
}

TEST(LammpsRealTest, CellVelocityGradientFromTheBoxChange) {
  // fix deform x erate -0.03 y erate -0.02: L = h-dot h^-1 = diag(e/(1 + e t)); the box is
  // linear in time so the central difference is exact.
  auto src = io::open_lammps(options("gran2d.atoms.dump"));
  for (std::int64_t k = 0; k < src->info().frames; ++k) {
    const FrameInfo fi = src->read_info(k);
    ASSERT_TRUE(fi.cell_velocity_gradient);
    const double t = fi.step * 0.001;
    EXPECT_NEAR((*fi.cell_velocity_gradient)(0, 0) * 1000.0, -0.03 / (1 - 0.03 * t), 1e-9)
        << "per step";
    EXPECT_NEAR((*fi.cell_velocity_gradient)(1, 1) * 1000.0, -0.02 / (1 - 0.02 * t), 1e-9);
    EXPECT_NEAR((*fi.cell_velocity_gradient)(0, 1), 0.0, 1e-15);
  }
}

TEST(LammpsRealTest, ContactsDetectedFromGeometryMatchBruteForceAndContactAtom) {
  for (const char* scene : {"gran2d.atoms.dump", "gran3d.atoms.dump", "gran2d.static.atoms.dump"}) {
    auto src = io::open_lammps(options(scene));
    ASSERT_TRUE(src->info().has_contacts);
    for (std::int64_t k = 0; k < src->info().frames; ++k) {
      const Frame f = src->read(k, {});
      const auto n = contacts_per_particle(f);
      const auto ref = brute_force_contacts(f);
      const auto cn = f.particles.column("c_cn").values<double>();
      for (std::size_t r = 0; r < n.size(); ++r) {
        ASSERT_EQ(n[r], ref[r]) << scene << " frame " << k << " row " << r;
        ASSERT_EQ(n[r], static_cast<int>(cn[r]))
            << scene << " frame " << k << " row " << r << " (compute contact/atom)";
      }
    }
  }
}

TEST(LammpsRealTest, GzipSequencesAndSingleFilesGiveTheSameFrames) {
  auto plain = io::open_lammps(options("gran3d.atoms.dump"));
  auto gz = io::open_lammps(options("gran3d.atoms.dump.gz"));
  ASSERT_EQ(plain->info().frames, gz->info().frames);
  for (std::int64_t k = gz->info().frames - 1; k >= 0; --k) {  // backwards: random access in a .gz
    const Frame a = plain->read(k, {}), b = gz->read(k, {});
    EXPECT_EQ(a.info.step, b.info.step);
    const auto& pa = a.particles.column("position");
    EXPECT_EQ(0, std::memcmp(pa.data(), b.particles.column("position").data(), pa.size_bytes()));
  }
  auto one = io::open_lammps(options("gran2d.atoms.dump"));
  auto seq =
      io::open_lammps(options("seq.*.dump"));  // LAMMPS's '*' = the timestep: 0, 400, ..., 2000
  ASSERT_EQ(seq->info().frames, one->info().frames);
  for (std::int64_t k = 0; k < one->info().frames; ++k) {
    const Frame a = one->read(k, {}), b = seq->read(k, {});
    EXPECT_EQ(a.info.step, b.info.step) << "ordered by timestep, not by file name";
    EXPECT_EQ(
        0, std::memcmp(a.particles.column("position").data(), b.particles.column("position").data(),
                       a.particles.column("position").size_bytes()));
  }
}

// Rates by finite differences on a real fix deform ... remap x run dumped every step. LAMMPS's
// velocity Verlet moves an atom by (v + f dt / 2m) dt in a step, and fix deform then maps it
// affinely into the new box, so the one-step finite difference must equal the total velocity
// (peculiar columns + the box's affine field) plus f dt / 2m, to O(L dt) of the velocity.
TEST(LammpsReal, FiniteDifferenceRatesMatchVerletStepsOfTheVelocityColumns) {
  auto fd_opt = options("gran2d.every_step.dump");
  fd_opt.timestep = 0.001;
  fd_opt.velocity = "peculiar";
  fd_opt.rates = "finite_difference";
  fd_opt.rate_interval = 1;
  auto col_opt = fd_opt;
  col_opt.rates = "velocity";
  auto fd = io::open_lammps(fd_opt);
  auto cols = io::open_lammps(col_opt);
  ASSERT_EQ(cols->info().frames, 7);
  ASSERT_EQ(fd->info().frames, 6) << "the last frame has no partner one step later";
  EXPECT_NE(fd->info().rates.find("finite differences"), std::string::npos);
  EXPECT_NE(fd->info().mean_field.find("cell"), std::string::npos);
  double worst = 0, vmax = 0;
  for (std::int64_t k = 0; k < fd->info().frames; ++k) {
    const Frame a = fd->read(k, {});
    const Frame b = cols->read(k, {});
    ASSERT_EQ(a.info.step, b.info.step);
    EXPECT_EQ(a.info.rates, RateSource::kFiniteDifference);
    EXPECT_EQ(a.info.rate_steps, 1);
    EXPECT_EQ(b.info.rates, RateSource::kVelocity);
    ASSERT_EQ(a.info.mean_field, MeanFieldSource::kCell);
    // fix deform erate: L = diag(erate / (1 + erate t)) exactly, from the forward box change.
    const double t = 0.001 * static_cast<double>(a.info.step - 2400);  // the fix starts at 2400
    EXPECT_NEAR((*a.info.mean_velocity_gradient)(0, 0), -0.03 / (1 - 0.03 * t), 1e-9);
    EXPECT_NEAR((*a.info.mean_velocity_gradient)(1, 1), -0.02 / (1 - 0.02 * t), 1e-9);
    const auto vfd = a.particles.column("velocity").values<double>();
    const auto v = b.particles.column("velocity").values<double>();  // total (converted)
    const auto f = b.particles.column("force").values<double>();
    const auto m = b.particles.column("mass").values<double>();
    for (std::size_t r = 0; r < b.particles.rows(); ++r)
      for (int q = 0; q < 2; ++q) {
        const double expect = v[r * 2 + q] + f[r * 2 + q] * 0.001 / (2 * m[r]);
        worst = std::max(worst, std::abs(vfd[r * 2 + q] - expect));
        vmax = std::max(vmax, std::abs(expect));
      }
  }
  EXPECT_GT(vmax, 0.1);
  EXPECT_LT(worst, 1e-4 * vmax) << "largest |v_fd - (v + f dt/2m)| " << worst;
}

// The trap: declaring these peculiar velocities total is caught from the positions.
TEST(LammpsReal, PeculiarVelocitiesDeclaredTotalAreWarnedAbout) {
  auto messages = std::make_shared<std::ostringstream>();
  auto logger = std::make_shared<spdlog::logger>(
      "capture", std::make_shared<spdlog::sinks::ostream_sink_mt>(*messages));
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(logger);
  logger->set_level(spdlog::level::debug);
  auto read_first = [&](const std::string& velocity, const std::string& file) {
    messages->str("");
    auto o = options(file);
    o.timestep = 0.001;
    o.velocity = velocity;
    io::open_lammps(o)->read(0, {});
    return messages->str();
  };
  // Frames one step apart, and the same run's frames 400 steps apart (thermal motion and
  // collisions in between: the fit must still tell).
  for (const char* file : {"gran2d.every_step.dump", "gran2d.atoms.dump"}) {
    const std::string as_total = read_first("total", file);
    const std::string as_peculiar = read_first("peculiar", file);
    EXPECT_NE(as_total.find("set velocity: peculiar"), std::string::npos) << as_total;
    EXPECT_EQ(as_peculiar.find("set velocity:"), std::string::npos) << as_peculiar;
  }
  spdlog::set_default_logger(previous);
}
