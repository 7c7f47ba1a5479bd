// Real LIGGGHTS output (tests/liggghts/make_scenes.sh, Debian's liggghts 3.8.0): granpipe's
// reading checked against LIGGGHTS's own numbers.
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "granpipe_io/lammps_source.hpp"
#include "shell.hpp"

using namespace granpipe;

namespace {

const std::string kScenes = LIGGGHTS_SCENES_DIR;
const std::vector<std::string> kAll = {
    "pos",    "vel",     "id",          "force",        "force_normal", "force_tangential",
    "torque", "history", "contactArea", "contactPoint", "delta"};

std::unique_ptr<io::TrajectorySource> open(const std::string& run,
                                           std::vector<std::string> keywords,
                                           const std::string& dir = kScenes) {
  io::LammpsSourceOptions o;
  o.format = "liggghts";
  o.base_dir = dir;
  o.atoms = {run + ".atoms.dump"};
  o.contacts = {run + ".contacts.dump"};
  o.contact_keywords = std::move(keywords);
  o.timestep = 1e-6;
  return io::open_lammps(o);
}

}  // namespace

// LIGGGHTS writes pair/gran/local values in one fixed order, whatever order the keywords are
// given in: the run with them reversed reads the same as the documented order.
TEST(LiggghtsReal, PairGranLocalKeywordOrderDoesNotChangeTheColumns) {
  auto a = open("all", kAll);
  std::vector<std::string> rev(kAll.rbegin(), kAll.rend());
  auto b = open("reversed", rev);
  ASSERT_EQ(a->info().frames, 7);
  ASSERT_EQ(b->info().frames, 7);
  for (std::int64_t k = 0; k < 7; ++k) {
    const Frame fa = a->read(k, {}), fb = b->read(k, {});
    ASSERT_TRUE(fa.contacts && fb.contacts);
    ASSERT_GT(fa.contacts->rows(), 700u);
    for (const char* c : {"force", "point", "overlap"}) {
      const auto va = fa.contacts->column(c).values<double>();
      const auto vb = fb.contacts->column(c).values<double>();
      ASSERT_TRUE(std::equal(va.begin(), va.end(), vb.begin(), vb.end())) << c;
    }
  }
}

// Debian's LIGGGHTS 3.8.0 compute contact/atom counts touching neighbours, not all those
// within the skin: it equals granpipe's coordination from the contact dump for every atom,
// although most neighbour pairs within the skin (0.2 diameters here) do not touch.
TEST(LiggghtsReal, CoordinationEqualsContactAtomForEveryAtom) {
  auto s = open("all", kAll);
  std::int64_t periodic = 0;
  for (std::int64_t k = 0; k < s->info().frames; ++k) {
    const Frame f = s->read(k, {});
    std::vector<int> n(f.particles.rows(), 0);
    const auto i = f.contacts->column("i").values<std::int64_t>();
    const auto j = f.contacts->column("j").values<std::int64_t>();
    const auto sh = f.contacts->column("shift").values<std::int32_t>();
    for (std::size_t c = 0; c < i.size(); ++c) {
      ++n[i[c]];
      ++n[j[c]];
      periodic += sh[3 * c] != 0 || sh[3 * c + 1] != 0 || sh[3 * c + 2] != 0;
    }
    const auto cn = f.particles.column("c_cn").values<double>();
    for (std::size_t r = 0; r < n.size(); ++r)
      ASSERT_EQ(n[r], cn[r]) << "frame " << k << " row " << r;
  }
  // The images resolved from geometry were checked against LIGGGHTS's periodicity flag.
  EXPECT_GT(periodic, 100);
}

// The contact forces (on id1, 6 significant digits) sum to each atom's force (full precision)
// in the frames with a fixed box (step 0 and the static phase after step 1000). While fix
// deform remaps positions after the forces are computed, pair/gran/local's output-time
// forces differ from f by about 5e-4 of the largest force, as LAMMPS's pair/local does.
TEST(LiggghtsReal, ContactForcesSumToTheAtomForces) {
  auto s = open("all", kAll);
  int checked = 0;
  for (std::int64_t k = 0; k < s->info().frames; ++k) {
    const Frame f = s->read(k, {});
    if (f.info.step != 0 && f.info.step <= 1000) continue;
    ++checked;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(3, f.particles.rows());
    const auto i = f.contacts->column("i").values<std::int64_t>();
    const auto j = f.contacts->column("j").values<std::int64_t>();
    const Column& F = f.contacts->column("force");  // i's force on j
    for (std::size_t c = 0; c < i.size(); ++c) {
      sum.col(j[c]) += F.row<double>(c);
      sum.col(i[c]) -= F.row<double>(c);
    }
    const Column& fa = f.particles.column("force");
    double fmax = 0, worst = 0;
    for (std::size_t r = 0; r < f.particles.rows(); ++r) {
      fmax = std::max(fmax, fa.row<double>(r).cwiseAbs().maxCoeff());
      worst = std::max(worst, (sum.col(r) - fa.row<double>(r)).cwiseAbs().maxCoeff());
    }
    EXPECT_GT(fmax, 0);
    EXPECT_LT(worst, 1e-5 * fmax) << "frame " << k;
  }
  EXPECT_EQ(checked, 3);
}

// Overlaps: the dump's delta against the geometry, |branch| = r_i + r_j - delta, to the
// precision of 6-digit box bounds (1e-6 of the cell) and 6-digit deltas.
TEST(LiggghtsReal, OverlapsAgreeWithTheGeometry) {
  auto s = open("all", kAll);
  const Frame f = s->read(s->info().frames - 1, {});
  const auto x = f.particles.column("position").values<double>();
  const auto r = f.particles.column("radius").values<double>();
  const auto i = f.contacts->column("i").values<std::int64_t>();
  const auto j = f.contacts->column("j").values<std::int64_t>();
  const auto sh = f.contacts->column("shift").values<std::int32_t>();
  const auto delta = f.contacts->column("overlap").values<double>();
  const Eigen::Matrix3d h = f.info.cell.h();
  double worst = 0;
  for (std::size_t c = 0; c < i.size(); ++c) {
    Eigen::Vector3d b = Eigen::Map<const Eigen::Vector3d>(x.data() + 3 * j[c]) -
                        Eigen::Map<const Eigen::Vector3d>(x.data() + 3 * i[c]);
    for (int q = 0; q < 3; ++q) b += h.col(q) * sh[3 * c + q];
    worst = std::max(worst, std::abs(b.norm() - (r[i[c]] + r[j[c]] - delta[c])));
  }
  EXPECT_LT(worst, 2e-6 * h.diagonal().maxCoeff()) << worst;
}

TEST(LiggghtsReal, SixDigitBoxBoundsAreWarnedAbout) {
  auto messages = std::make_shared<std::ostringstream>();
  auto previous = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>(
      "capture", std::make_shared<spdlog::sinks::ostream_sink_mt>(*messages)));
  auto s = open("all", kAll);
  for (std::int64_t k = 0; k < s->info().frames; ++k) s->read(k, {});  // frame 0's box is round
  spdlog::set_default_logger(previous);
  const std::string m = messages->str();
  EXPECT_NE(m.find("box bounds have 6 significant digits (LIGGGHTS writes them"), std::string::npos)
      << m;
  EXPECT_EQ(m.find("box bounds"), m.rfind("box bounds")) << "once";
  // The contact forces' precision is the contact dump's, and the warning names that file.
  EXPECT_NE(m.find("all.contacts.dump: contact forces have at most 6 significant digits"),
            std::string::npos)
      << m;
}

// A subset of keywords; and keywords that do not match the dumped columns are refused.
TEST(LiggghtsReal, KeywordSubsetsAndMismatchesAreHandled) {
  auto some = open("some", {"force", "id", "delta"});
  const Frame f = some->read(2, {});
  auto all = open("all", kAll);
  const Frame g = all->read(2, {});
  const auto a = f.contacts->column("force").values<double>();
  const auto b = g.contacts->column("force").values<double>();
  EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end()));
  try {
    open("some", kAll);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("contact_keywords make 35 pair/gran/local values"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(open("some", {"id", "forces"}), InputError);
}

// The advice for full precision is a dump_modify line that Debian's LIGGGHTS 3.8 accepts (it
// refuses LAMMPS's "format float %.16g"): the scene is run again with the line granpipe gave,
// and its contact forces then have their 16 digits and no warning.
TEST(LiggghtsReal, TheFullPrecisionAdviceIsALineLiggghtsAccepts) {
  auto capture = [](const std::function<void()>& f) {
    auto messages = std::make_shared<std::ostringstream>();
    auto previous = spdlog::default_logger();
    spdlog::set_default_logger(std::make_shared<spdlog::logger>(
        "capture", std::make_shared<spdlog::sinks::ostream_sink_mt>(*messages)));
    f();
    spdlog::set_default_logger(previous);
    return messages->str();
  };
  const std::string m = capture([] { open("some", {"force", "id", "delta"})->read(0, {}); });
  const std::size_t at = m.find("dump_modify ID format \"");
  ASSERT_NE(at, std::string::npos) << m;
  std::string line = m.substr(at, m.find('\n', at) - at);
  line.replace(line.find(" ID "), 4, " d2 ");
  EXPECT_EQ(line, "dump_modify d2 format \"" +
                      std::string("%.16g %.16g %.16g %.16g %.16g %.16g %.16g") + "\"");
  const auto dir = test::scratch("liggghts_advice", "run");
  std::ifstream in(std::string(GRANPIPE_SOURCE_DIR) + "/tests/liggghts/gran3d.in");
  std::ofstream out(dir / "advised.in");
  for (std::string l; std::getline(in, l);) {
    out << l << "\n";
    if (l.rfind("dump            d2", 0) == 0) out << line << "\n";
  }
  out.close();
  std::string cols;
  for (int q = 1; q <= 7; ++q) cols += " c_cp[" + std::to_string(q) + "]";
  const auto r = test::sh("cd " + dir.string() +
                          " && liggghts -in advised.in -log advised.log -screen none -var kw "
                          "'force id delta' -var out some -var cols '" +
                          cols + "'");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::string again = capture([&] {
    open("some", {"force", "id", "delta"}, dir.string())->read(0, {});
  });
  EXPECT_EQ(again.find("contact forces have at most 6"), std::string::npos) << again;
}

// fix deform 1 x erate -3.7777 y erate -2.3131 remap x over steps 0-1000: the mean field at
// the frames inside that stretch (central differences of the box) is erate L0 / L(t) on each
// axis and 0 on z. The box bounds have 6 digits: the rate is known to about 1e-3 of itself.
TEST(LiggghtsReal, TheMeanFieldIsTheFixDeformRate) {
  auto s = open("all", kAll);
  const Frame f0 = s->read(0, {});
  const double lx0 = f0.info.cell.h()(0, 0), ly0 = f0.info.cell.h()(1, 1);
  for (std::int64_t k = 1; k <= 3; ++k) {
    const Frame f = s->read(k, {});
    ASSERT_TRUE(f.info.mean_velocity_gradient);
    const Eigen::Matrix3d L = *f.info.mean_velocity_gradient;
    const double wx = -3.7777 * lx0 / f.info.cell.h()(0, 0);
    const double wy = -2.3131 * ly0 / f.info.cell.h()(1, 1);
    EXPECT_NEAR(L(0, 0), wx, 2e-3 * std::abs(wx)) << "frame " << k;
    EXPECT_NEAR(L(1, 1), wy, 2e-3 * std::abs(wy)) << "frame " << k;
    EXPECT_NEAR(L(2, 2), 0.0, 1e-3 * std::abs(wy)) << "frame " << k;
  }
}
