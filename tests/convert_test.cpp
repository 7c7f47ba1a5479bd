// granpipe convert on real LAMMPS output: dumps -> H5MD -> dumps, with LAMMPS itself
// (Debian's lmp, read_dump) reading granpipe's dump back.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "granpipe_io/h5md_reader.hpp"
#include "granpipe_io/lammps_source.hpp"
#include "shell.hpp"

namespace fs = std::filesystem;
using namespace granpipe;

namespace {
const std::string kBin = std::string(GRANPIPE_BINARY_DIR) + "/granpipe";
const fs::path kScenes = LAMMPS_SCENES_DIR;
using granpipe::test::sh;

struct Scene {
  std::string name, atoms, contacts;
  int dim;
};

io::LammpsSourceOptions dump_options(const fs::path& atoms, const fs::path& contacts,
                                     bool granpipe_written) {
  io::LammpsSourceOptions o;
  o.atoms = {atoms.string()};
  o.timestep = 0.001;
  o.has_contact_columns = !contacts.empty();
  if (!contacts.empty()) {
    o.contacts = {contacts.string()};
    if (granpipe_written) {  // the documented columns of granpipe's dump local
      o.contact_columns.id1 = "id1";
      o.contact_columns.id2 = "id2";
      o.contact_columns.force = {"fx", "fy", "fz"};
    } else {  // compute pair/local dist fx fy fz p1 p2 p3: normal + tangential
      o.contact_columns.id1 = "c_ppl[1]";
      o.contact_columns.id2 = "c_ppl[2]";
      o.contact_columns.force = {"c_pl[2]+c_pl[5]", "c_pl[3]+c_pl[6]", "c_pl[4]+c_pl[7]"};
    }
    o.contact_columns.force_on = "id1";
  }
  return o;
}

/// x + h image: the continuous position, whatever the wrapping.
Eigen::MatrixXd unwrapped(const Frame& f) {
  const int d = f.info.dim;
  const auto x = f.particles.column("position").values<double>();
  const Column* im = f.particles.find("image");
  Eigen::MatrixXd u(d, f.particles.rows());
  for (std::size_t r = 0; r < f.particles.rows(); ++r) {
    Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(x.data() + r * d, d);
    if (im)
      for (int q = 0; q < d; ++q)
        p += f.info.cell.h().topLeftCorner(d, d).col(q) * im->values<std::int32_t>()[r * d + q];
    u.col(static_cast<Eigen::Index>(r)) = p;
  }
  return u;
}

/// (id_i, id_j) -> granpipe force (i's on j), with each pair in one orientation.
std::map<std::pair<std::int64_t, std::int64_t>, Eigen::VectorXd> contact_forces(const Frame& f) {
  std::map<std::pair<std::int64_t, std::int64_t>, Eigen::VectorXd> out;
  const auto ids = f.particles.column("id").values<std::int64_t>();
  const auto i = f.contacts->column("i").values<std::int64_t>();
  const auto j = f.contacts->column("j").values<std::int64_t>();
  const Column& F = f.contacts->column("force");
  for (std::size_t k = 0; k < i.size(); ++k) {
    Eigen::VectorXd v = F.row<double>(k);
    std::int64_t a = ids[i[k]], b = ids[j[k]];
    if (a > b) {
      std::swap(a, b);
      v = -v;
    }
    out[{a, b}] = v;
  }
  return out;
}

void expect_same_frame(const Frame& a, const Frame& b, double tol, const std::string& what) {
  SCOPED_TRACE(what + " step " + std::to_string(a.info.step));
  ASSERT_EQ(a.info.step, b.info.step);
  EXPECT_NEAR(a.info.time, b.info.time, 1e-12);
  ASSERT_EQ(a.particles.rows(), b.particles.rows());
  const int d = a.info.dim;
  EXPECT_LE((a.info.cell.h() - b.info.cell.h()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.info.cell.origin() - b.info.cell.origin()).head(d).cwiseAbs().maxCoeff(), tol);
  const auto ia = a.particles.column("id").values<std::int64_t>();
  const auto ib = b.particles.column("id").values<std::int64_t>();
  ASSERT_TRUE(std::equal(ia.begin(), ia.end(), ib.begin()));
  EXPECT_LE((unwrapped(a) - unwrapped(b)).cwiseAbs().maxCoeff(), tol);
  for (const char* c : {"velocity", "force", "radius", "angular_velocity"}) {
    const Column* ca = a.particles.find(c);
    const Column* cb = b.particles.find(c);
    if (!ca && !cb) continue;
    ASSERT_TRUE(ca && cb) << c;
    const auto va = ca->values<double>(), vb = cb->values<double>();
    ASSERT_EQ(va.size(), vb.size()) << c;
    for (std::size_t k = 0; k < va.size(); ++k) ASSERT_NEAR(va[k], vb[k], tol) << c << " " << k;
  }
  if (a.contacts && b.contacts && a.contacts->has("force") && b.contacts->has("force")) {
    const auto fa = contact_forces(a), fb = contact_forces(b);
    ASSERT_EQ(fa.size(), fb.size());
    for (const auto& [key, v] : fa) {
      ASSERT_TRUE(fb.count(key)) << key.first << "-" << key.second;
      EXPECT_LE((v - fb.at(key)).cwiseAbs().maxCoeff(), tol);
    }
  }
}

class ConvertTest : public testing::TestWithParam<Scene> {};

// dump -> H5MD -> dump, each identical to the original; LAMMPS reads the last one.
TEST_P(ConvertTest, RoundTripsThroughH5mdAndLammpsReadsTheResult) {
  const Scene& s = GetParam();
  const fs::path dir = granpipe::test::scratch("granpipe_convert", s.name);
  const fs::path yaml = dir / "source.yaml";
  std::ofstream(yaml) << "source:\n  format: lammps\n  atoms: " << (kScenes / s.atoms).string()
                      << "\n  contacts: " << (kScenes / s.contacts).string()
                      << "\n  timestep: 0.001\n  velocity: peculiar\n"
                      << "  contact_columns:\n    id1: \"c_ppl[1]\"\n    id2: \"c_ppl[2]\"\n"
                      << "    force: [\"c_pl[2]+c_pl[5]\", \"c_pl[3]+c_pl[6]\", "
                         "\"c_pl[4]+c_pl[7]\"]\n    force_on: id1\n";
  auto r = sh(kBin + " -q convert " + yaml.string() + " " + (dir / "t.h5").string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = sh(kBin + " -q convert " + (dir / "t.h5").string() + " " + (dir / "back.dump").string());
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_TRUE(fs::exists(dir / "back.contacts.dump"));
  EXPECT_FALSE(fs::exists(dir / "back.dump.partial"));

  auto orig_opt = dump_options(kScenes / s.atoms, kScenes / s.contacts, false);
  orig_opt.velocity = "peculiar";
  auto orig = io::open_lammps(orig_opt);
  io::H5mdReader h5((dir / "t.h5").string());
  auto back = io::open_lammps(dump_options(dir / "back.dump", dir / "back.contacts.dump", true));
  ASSERT_EQ(h5.info().frames, orig->info().frames);
  ASSERT_EQ(back->info().frames, orig->info().frames);
  for (std::int64_t k = 0; k < orig->info().frames; ++k) {
    const Frame o = orig->read(k, {});
    const Frame h = h5.read(k, {});
    const Frame b = back->read(k, {});
    expect_same_frame(o, h, 0.0, "H5MD");  // H5MD holds the doubles as read: exact
    // granpipe's dump re-wraps positions (exact to rounding) and holds the total velocities.
    expect_same_frame(h, b, 1e-12, "granpipe's dump");
  }

  // Units: the dump's numbers declared as SI and rescaled into metal (A, ps, eV/A), then back:
  // the cell, positions and velocities scale by the styles' factors, and the round trip
  // returns the original to rounding.
  r = sh(kBin + " -q convert " + (dir / "t.h5").string() + " " + (dir / "metal.h5").string() +
         " --units si --to-units metal");
  ASSERT_EQ(r.code, 0) << r.out;
  r = sh(kBin + " -q convert " + (dir / "metal.h5").string() + " " + (dir / "si.h5").string() +
         " --to-units si");
  ASSERT_EQ(r.code, 0) << r.out;
  io::H5mdReader metal((dir / "metal.h5").string()), si((dir / "si.h5").string());
  EXPECT_EQ(metal.info().units, "metal");
  EXPECT_EQ(si.info().units, "si");
  for (std::int64_t k = 0; k < orig->info().frames; ++k) {
    const Frame h = h5.read(k, {}), m = metal.read(k, {});
    const int d = s.dim;  // a 2D cell's third axis is no length
    const Eigen::MatrixXd hh = h.info.cell.h().topLeftCorner(d, d);
    EXPECT_LE((m.info.cell.h().topLeftCorner(d, d) - 1e10 * hh).cwiseAbs().maxCoeff(),
              1e-5 * hh.cwiseAbs().maxCoeff())
        << k;
    EXPECT_NEAR(m.info.time, 1e12 * h.info.time, 1e-3 * std::abs(h.info.time) + 1e-300);
    const auto vh = h.particles.column("velocity").values<double>();
    const auto vm = m.particles.column("velocity").values<double>();
    for (std::size_t q = 0; q < vh.size(); ++q) ASSERT_NEAR(vm[q], 1e-2 * vh[q], 1e-15) << q;
    expect_same_frame(h, si.read(k, {}), 1e-12, "si -> metal -> si");
  }

  // LAMMPS reads granpipe's dump (read_dump, box yes) and writes it again at full precision.
  const Frame last = h5.read(h5.info().frames - 1, {});
  const fs::path in = dir / "readback.in";
  std::ofstream(in) << "units lj\natom_style sphere\nboundary p p p\n"
                    << (s.dim == 2 ? "dimension 2\nregion box block 0 1 0 1 -0.5 0.5\n"
                                   : "region box prism 0 1 0 1 0 1 0 0 0\n")
                    << "create_box 1 box\nread_dump " << (dir / "back.dump").string() << " "
                    << last.info.step
                    << (s.dim == 2 ? " x y vx vy ix iy" : " x y z vx vy vz ix iy iz")
                    << " box yes add keep\n"
                    << "write_dump all custom " << (dir / "lammps.dump").string()
                    << " id x y z ix iy iz vx vy vz modify format float %.17g sort id\n";
  r = sh("cd " + dir.string() + " && lmp -in " + in.string() + " -log none -screen none");
  ASSERT_EQ(r.code, 0) << r.out;
  io::LammpsSourceOptions lo;
  lo.atoms = {(dir / "lammps.dump").string()};
  lo.dimension = s.dim;
  lo.detect_contacts = false;
  const Frame l = io::open_lammps(lo)->read(0, {});
  EXPECT_EQ(l.info.step, last.info.step);
  ASSERT_EQ(l.particles.rows(), last.particles.rows());
  EXPECT_LT((l.info.cell.h() - last.info.cell.h()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((unwrapped(l) - unwrapped(last)).cwiseAbs().maxCoeff(), 1e-12);
  const auto vl = l.particles.column("velocity").values<double>();
  const auto vh = last.particles.column("velocity").values<double>();
  for (std::size_t k = 0; k < vl.size(); ++k) ASSERT_EQ(vl[k], vh[k]) << k;
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, ConvertTest,
    testing::Values(Scene{"gran2d", "gran2d.atoms.dump", "gran2d.contacts.dump", 2},
                    Scene{"gran3d_tri", "gran3d.atoms.dump", "gran3d.contacts.dump", 3}),
    [](const auto& info) { return info.param.name; });

TEST(ConvertErrors, NamesWhatIsWrongAndLeavesNoPartialFile) {
  const fs::path dir = granpipe::test::scratch("granpipe_convert", "errors");
  auto r = sh(kBin + " convert " + (kScenes / "gran2d.atoms.dump").string() + " " +
              (dir / "out.xyz").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("cannot tell the output format"), std::string::npos) << r.out;
  r = sh(kBin + " convert " + (dir / "missing.dump").string() + " " + (dir / "o.h5").string());
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("missing.dump"), std::string::npos) << r.out;
  // A damaged dump: the complete frames are not enough for a whole conversion; the error
  // names the damage and no output (nor a .partial) is left.
  std::ifstream whole(kScenes / "gran2d.static.atoms.dump", std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(whole)), {});
  std::ofstream(dir / "cut.dump", std::ios::binary) << text.substr(0, text.size() * 2 / 3);
  r = sh(kBin + " -q convert " + (dir / "cut.dump").string() + " " + (dir / "cut.h5").string());
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("cut.dump"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "cut.h5"));
  EXPECT_FALSE(fs::exists(dir / "cut.h5.partial"));
}

}  // namespace
