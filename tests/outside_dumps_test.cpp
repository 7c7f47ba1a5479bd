// The ways outside dumps broke the reader, each on a synthetic file whose answer is known by
// construction: frames larger than the read window in a box that deforms, tilt flips,
// restarts appended, miscounted frames, inverted boxes, damaged .gz, a dump local given as
// atoms, and an index made stale by a rewrite that kept size and mtime.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "granpipe_io/lammps_source.hpp"

using namespace granpipe;
namespace fs = std::filesystem;

namespace {

fs::path dir() {
  static const fs::path d = [] {
    const fs::path p =
        fs::temp_directory_path() / ("granpipe_outside_test_" + std::to_string(getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  std::ofstream(p, std::ios::binary) << text;
  fs::remove(p.string() + ".gpidx");
  return p;
}

fs::path write_gz(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  gzFile g = gzopen(p.c_str(), "wb6");
  gzwrite(g, text.data(), static_cast<unsigned>(text.size()));
  gzclose(g);
  fs::remove(p.string() + ".gpidx");
  return p;
}

io::LammpsSourceOptions options(const std::vector<fs::path>& files) {
  io::LammpsSourceOptions o;
  for (const auto& f : files) o.atoms.push_back(f.string());
  o.dimension = 2;
  o.detect_contacts = false;
  return o;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// One frame of a 2D dump: an upper-triangular cell h = [[lx, xy], [0, ly]] at the origin,
/// written as LAMMPS writes it (bounding box and tilt for a tilted cell), and atoms at the
/// fractional places `s`, wrapped into the cell with image flags when `images` is set.
struct Frame2 {
  std::int64_t step = 0;
  double lx = 10, ly = 10, xy = 0;
  bool tilted = false, images = true;
};

/// The atoms' unwrapped positions are x = h_true s (h_true continuous in time; the written
/// cell may be a flipped basis of it: h = h_true M).
std::string frame_text(const Frame2& f, const std::vector<Eigen::Vector2d>& x) {
  std::ostringstream s;
  s.precision(17);
  s << "ITEM: TIMESTEP\n" << f.step << "\nITEM: NUMBER OF ATOMS\n" << x.size() << "\n";
  if (f.tilted)
    s << "ITEM: BOX BOUNDS xy xz yz pp pp pp\n"
      << std::min(0.0, f.xy) << " " << f.lx + std::max(0.0, f.xy) << " " << f.xy << "\n0 " << f.ly
      << " 0\n-0.5 0.5 0\n";
  else
    s << "ITEM: BOX BOUNDS pp pp pp\n0 " << f.lx << "\n0 " << f.ly << "\n-0.5 0.5\n";
  s << "ITEM: ATOMS id type x y z" << (f.images ? " ix iy" : "") << "\n";
  Eigen::Matrix2d h;
  h << f.lx, f.xy, 0, f.ly;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const Eigen::Vector2d sf = h.inverse() * x[k];
    const Eigen::Vector2d n(std::floor(sf[0]), std::floor(sf[1]));
    const Eigen::Vector2d w = x[k] - h * n;
    s << k + 1 << " 1 " << w[0] << " " << w[1] << " 0";
    if (f.images) s << " " << n[0] << " " << n[1];
    s << "\n";
  }
  return s.str();
}

std::vector<Eigen::Vector2d> random_points(std::size_t n, double lx, double ly, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector2d> x(n);
  for (auto& p : x) p = {u(rng) * lx, u(rng) * ly};
  return x;
}

}  // namespace

// The reported defect: reading the neighbour frames' boxes (for the cell's rate) moved the
// file position under a frame streamed through the 1 MiB window.
TEST(OutsideDumps, DeformingBoxFramesLargerThanTheWindowReadAsWhenSplit) {
  const std::size_t n = 45000;  // above 2 MiB a frame
  const auto x0 = random_points(n, 100, 100, 1);
  std::string whole;
  std::vector<fs::path> split;
  for (int k = 0; k < 4; ++k) {
    Frame2 f;
    f.step = 100 * k;
    f.lx = f.ly = 100 * (1 - 0.01 * k);  // the box shrinks; atoms move with it
    std::vector<Eigen::Vector2d> x = x0;
    for (auto& p : x) p *= 1 - 0.01 * k;
    const std::string t = frame_text(f, x);
    ASSERT_GT(t.size(), std::size_t{2} << 20);
    whole += t;
    split.push_back(write("split." + std::to_string(k) + ".dump", t));
  }
  for (const fs::path& p : {write("deforming.dump", whole), write_gz("deforming.dump.gz", whole)}) {
    auto a = io::open_lammps(options({p}));
    ASSERT_EQ(a->info().frames, 4) << p;
    ASSERT_TRUE(a->info().has_cell_velocity_gradient);
    for (std::int64_t k = 0; k < 4; ++k) {
      const Frame fa = a->read(k, {});
      const Frame fb = io::open_lammps(options({split[static_cast<std::size_t>(k)]}))->read(0, {});
      ASSERT_EQ(fa.particles.rows(), n);
      const auto xa = fa.particles.column("position").values<double>();
      const auto xb = fb.particles.column("position").values<double>();
      ASSERT_TRUE(std::equal(xa.begin(), xa.end(), xb.begin())) << p << " frame " << k;
      // The box shrinks by 1% of its first size every 100 steps: L = -0.01/100 / (1 - 0.01 k)
      const double rate = -1e-4 / (1 - 0.01 * static_cast<double>(k));
      EXPECT_NEAR((*fa.info.mean_velocity_gradient)(0, 0), rate, 1e-12) << k;
      EXPECT_NEAR((*fa.info.mean_velocity_gradient)(1, 1), rate, 1e-12) << k;
    }
  }
}

// fix deform ... xy erate R remap x flip yes: the tilt grows by R ly per unit time, and
// LAMMPS flips it (xy -> xy - lx, image flags changed with it) when it passes lx / 2. The
// flip changes the basis, not the space: the rate stays R across it.
TEST(OutsideDumps, TiltFlipIsNoJumpInTheMeanField) {
  const double lx = 10, ly = 8, rate = 0.001, dt_step = 1.0;
  const auto s = random_points(300, 1, 1, 2);
  std::string text, no_images;
  for (int k = 0; k < 6; ++k) {
    Frame2 f;
    f.step = 100 * k;
    f.lx = lx;
    f.ly = ly;
    f.tilted = true;
    const double xy_true = 2.7 + rate * ly * f.step * dt_step;  // 2.7 ... 6.7: one flip
    f.xy = xy_true > lx / 2 ? xy_true - lx : xy_true;
    Eigen::Matrix2d h_true;
    h_true << lx, xy_true, 0, ly;
    std::vector<Eigen::Vector2d> x;
    for (const auto& p : s) x.push_back(h_true * p);
    text += frame_text(f, x);
    f.images = false;
    no_images += frame_text(f, x);
  }
  for (const std::string rates : {"velocity", "finite_difference"})
    for (const fs::path& p : {write("flip.dump", text), write("flip_no_images.dump", no_images)}) {
      io::LammpsSourceOptions o = options({p});
      o.rates = rates;
      o.rate_interval = 100;
      o.timestep = dt_step;
      auto src = io::open_lammps(o);
      for (std::int64_t k = 0; k < src->info().frames; ++k) {
        const Frame f = src->read(k, {});
        ASSERT_TRUE(f.info.mean_velocity_gradient);
        const Eigen::Matrix3d L = *f.info.mean_velocity_gradient;
        EXPECT_NEAR(L(0, 1), rate, 1e-12) << rates << " " << p << " frame " << k;
        EXPECT_NEAR(L(0, 0), 0, 1e-12);
        EXPECT_NEAR(L(1, 1), 0, 1e-12);
        EXPECT_NEAR(L(1, 0), 0, 1e-12);
        if (rates == "velocity") continue;
        // Affine motion: every finite-difference velocity is L x, flip or not.
        const auto x = f.particles.column("position").values<double>();
        const auto v = f.particles.column("velocity").values<double>();
        for (std::size_t r = 0; r < f.particles.rows(); ++r)
          ASSERT_NEAR(v[2 * r], rate * x[2 * r + 1], 1e-9) << p << " frame " << k << " row " << r;
      }
    }
}

TEST(OutsideDumps, RepeatedStepsAreRefusedOrTheLaterCopyKept) {
  // Steps 0 400 800 1200, then a restart from 800 appended: 800 1200 1600. The second run's
  // atoms sit elsewhere (x shifted by 1), so the copy kept is visible.
  const auto x = random_points(20, 10, 10, 3);
  std::string text;
  std::vector<std::int64_t> offsets;
  for (std::int64_t step : {0, 400, 800, 1200, 800, 1200, 1600}) {
    Frame2 f;
    f.step = step;
    std::vector<Eigen::Vector2d> xs = x;
    if (offsets.size() >= 4)
      for (auto& p : xs) p[0] += 1;
    offsets.push_back(static_cast<std::int64_t>(text.size()));
    text += frame_text(f, xs);
  }
  const fs::path p = write("restarted.dump", text);
  const std::string e = error_of([&] { io::open_lammps(options({p})); });
  EXPECT_NE(e.find("restarted.dump:"), std::string::npos) << e;
  EXPECT_NE(e.find("step 800 (byte " + std::to_string(offsets[4]) + ")"), std::string::npos) << e;
  EXPECT_NE(e.find("after step 1200"), std::string::npos) << e;
  EXPECT_NE(e.find("repeated_steps: keep_later"), std::string::npos) << e;

  io::LammpsSourceOptions o = options({p});
  o.repeated_steps = "keep_later";
  std::ostringstream log;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(log);
  auto old = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("t", sink));
  auto src = io::open_lammps(o);
  spdlog::set_default_logger(old);
  EXPECT_NE(log.str().find("the 2 earlier frame(s) from step 800 on"), std::string::npos)
      << log.str();
  ASSERT_EQ(src->info().frames, 5);
  const std::vector<std::int64_t> steps{0, 400, 800, 1200, 1600};
  for (std::int64_t k = 0; k < 5; ++k) {
    const Frame f = src->read(k, {});
    EXPECT_EQ(f.info.step, steps[static_cast<std::size_t>(k)]);
    const double x0 = f.particles.column("position").values<double>()[0];
    const double want = std::fmod(x[0][0] + (k >= 2 ? 1 : 0), 10.0);
    EXPECT_NEAR(x0, want, 1e-12) << "frame " << k << ": the later copy of each step";
  }
  // Across files too: a second file that repeats the first's last steps.
  const fs::path a = write("part.a.dump", text.substr(0, static_cast<std::size_t>(offsets[4])));
  const fs::path b = write("part.b.dump", text.substr(static_cast<std::size_t>(offsets[4])));
  EXPECT_NE(error_of([&] {
              io::open_lammps(options({a, b}));
            }).find("does not come after"),
            std::string::npos);
  o = options({a, b});
  o.repeated_steps = "keep_later";
  EXPECT_EQ(io::open_lammps(o)->info().frames, 5);
}

TEST(OutsideDumps, ACountSmallerThanTheLinesRefusesThatFrame) {
  const auto x = random_points(6, 10, 10, 4);
  Frame2 f;
  std::string text = frame_text(f, x);
  f.step = 100;
  std::string second = frame_text(f, x);
  second.replace(second.find("ATOMS\n6"), 7, "ATOMS\n5");  // one line more than it says
  const std::size_t second_at = text.size();
  text += second;
  f.step = 200;
  text += frame_text(f, x);
  const fs::path p = write("miscounted.dump", text);
  auto src = io::open_lammps(options({p}));
  EXPECT_EQ(src->info().frames, 2) << "frame 0, then the damaged frame 1";
  EXPECT_EQ(src->read(0, {}).particles.rows(), 6u);
  const std::string e = error_of([&] { src->read(1, {}); });
  EXPECT_NE(e.find("miscounted.dump:16 (frame 1)"), std::string::npos) << e;
  EXPECT_NE(e.find("step 100"), std::string::npos) << e;
  EXPECT_NE(e.find("NUMBER OF ATOMS says 5, but more atom lines follow"), std::string::npos) << e;
  EXPECT_NE(e.find("byte " + std::to_string(second_at)), std::string::npos) << e;
}

TEST(OutsideDumps, AnInvertedBoxIsRefused) {
  const auto x = random_points(3, 10, 10, 5);
  Frame2 f;
  std::string text = frame_text(f, x);
  f.step = 100;
  std::string bad = frame_text(f, x);
  bad.replace(bad.find("0 10\n0 10"), 9, "10 0\n0 10");  // xlo 10 > xhi 0
  const fs::path p = write("inverted.dump", text + bad);
  auto src = io::open_lammps(options({p}));
  ASSERT_EQ(src->info().frames, 2);
  src->read(0, {});
  const std::string e = error_of([&] { src->read(1, {}); });
  EXPECT_NE(e.find("inverted.dump:"), std::string::npos) << e;
  EXPECT_NE(e.find("(frame 1)"), std::string::npos) << e;
  EXPECT_NE(e.find("xhi must exceed xlo"), std::string::npos) << e;
}

TEST(OutsideDumps, ADamagedGzipKeepsTheFramesBeforeTheDamage) {
  std::string text;
  const auto x = random_points(3000, 10, 10, 6);
  for (int k = 0; k < 8; ++k) {
    Frame2 f;
    f.step = 100 * k;
    text += frame_text(f, x);
  }
  const fs::path good = write_gz("good.dump.gz", text);
  std::string gz;
  {
    std::ifstream in(good, std::ios::binary);
    gz.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::string flipped = gz;
  flipped[flipped.size() * 3 / 4] ^= 0x10;
  for (const auto& [name, bytes] : {std::pair{"cut.dump.gz", gz.substr(0, gz.size() / 2)},
                                    std::pair{"flipped.dump.gz", flipped}}) {
    const fs::path p = write(name, bytes);
    auto src = io::open_lammps(options({p}));
    const std::int64_t n = src->info().frames;
    ASSERT_GE(n, 2) << name << ": the frames before the damage are kept";
    ASSERT_LE(n, 8) << name;
    auto whole = io::open_lammps(options({good}));
    // A cut stream breaks off where it was cut. A flipped bit may decode as other digits,
    // which only the stream's check value at its end reveals: the frames well before the flip
    // are exact, and reading past the last complete frame names the damage.
    const std::int64_t exact = name == std::string("cut.dump.gz") ? n - 1 : n / 2;
    for (std::int64_t k = 0; k < exact; ++k) {
      const Frame fa = src->read(k, {}), fb = whole->read(k, {});
      const auto a = fa.particles.column("position").values<double>();
      const auto b = fb.particles.column("position").values<double>();
      ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << name << " frame " << k;
    }
    const std::string e = error_of([&] { src->read(n - 1, {}); });
    EXPECT_NE(e.find(name), std::string::npos) << e;
    EXPECT_EQ(e.find("<fd:"), std::string::npos) << e;
    EXPECT_NE(e.find(name == std::string("cut.dump.gz") ? "truncated?" : "gzip stream is damaged"),
              std::string::npos)
        << e;
  }
}

TEST(OutsideDumps, ADumpLocalGivenAsAtomsSaysWhereItBelongs) {
  const fs::path p = write("local.dump",
                           "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp "
                           "pp\n0 1\n0 1\n0 1\nITEM: ENTRIES c_p[1] c_p[2] c_f[1]\n1 2 0.5\n");
  const std::string e = error_of([&] { io::open_lammps(options({p})); });
  EXPECT_NE(e.find("local.dump:"), std::string::npos) << e;
  EXPECT_NE(e.find("dump local"), std::string::npos) << e;
  EXPECT_NE(e.find("'contacts:'"), std::string::npos) << e;
}

// The saved index is rebuilt when the file changes under it, even with the same size and mtime.
TEST(OutsideDumps, AnIndexOfAFileRewrittenWithTheSameSizeAndMtimeIsRebuilt) {
  Frame2 f;
  const auto three = random_points(3, 10, 10, 7), seven = random_points(7, 10, 10, 8);
  auto fixed_width = [](std::vector<Eigen::Vector2d> x) {
    for (auto& p : x) p = {1.5, 2.5};  // every atom line the same length
    return x;
  };
  const std::string a = frame_text(f, fixed_width(three)) + frame_text(f, fixed_width(seven));
  std::string b = frame_text(f, fixed_width(seven)) + frame_text(f, fixed_width(three));
  b.replace(b.find("TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3"), 11, "TIMESTEP\n5\n");
  std::string a2 = a;
  a2.replace(a2.rfind("TIMESTEP\n0\n"), 11, "TIMESTEP\n5\n");
  ASSERT_EQ(a2.size(), b.size());
  const fs::path p = write("rewritten.dump", a2);
  struct stat st {};
  ASSERT_EQ(::stat(p.c_str(), &st), 0);
  EXPECT_EQ(io::open_lammps(options({p}))->read(0, {}).particles.rows(), 3u);
  ASSERT_TRUE(fs::exists(p.string() + ".gpidx"));
  std::ofstream(p, std::ios::binary | std::ios::trunc) << b;
  const timespec times[2] = {st.st_atim, st.st_mtim};
  ASSERT_EQ(::utimensat(AT_FDCWD, p.c_str(), times, 0), 0);
  auto src = io::open_lammps(options({p}));
  EXPECT_EQ(src->read(0, {}).particles.rows(), 7u);
  EXPECT_EQ(src->read(1, {}).particles.rows(), 3u);
}

// rate_geometry: mid puts the frame at the interval's middle: positions x + disp/2, the cell
// (h1 + h2)/2, and the cell's rate evaluated there. For affine motion in a shrinking box the
// velocities are then L(mid) x(mid) exactly, as they are L(start) x(start) with the default.
TEST(OutsideDumps, MidGeometryIsTheIntervalsMiddleAndExactForAffineMotion) {
  const auto x0 = random_points(500, 100, 100, 9);
  std::string text;
  for (int k = 0; k < 3; ++k) {
    Frame2 f;
    f.step = 100 * k;
    f.lx = f.ly = 100 * (1 - 0.01 * k);
    std::vector<Eigen::Vector2d> x = x0;
    for (auto& p : x) p *= 1 - 0.01 * k;
    text += frame_text(f, x);
  }
  const fs::path p = write("shrinking.dump", text);
  for (const std::string geometry : {"start", "mid"}) {
    io::LammpsSourceOptions o = options({p});
    o.rates = "finite_difference";
    o.rate_interval = 100;
    o.rate_geometry = geometry;
    auto src = io::open_lammps(o);
    ASSERT_EQ(src->info().frames, 2);
    for (std::int64_t k = 0; k < 2; ++k) {
      const Frame f = src->read(k, {});
      const double at = 1 - 0.01 * static_cast<double>(k) - (geometry == "mid" ? 0.005 : 0.0);
      EXPECT_NEAR(f.info.cell.h()(0, 0), 100 * at, 1e-9) << geometry << k;
      const double L = (*f.info.mean_velocity_gradient)(0, 0);
      EXPECT_NEAR(L, -1e-4 / at, 1e-15) << geometry << k;
      const auto x = f.particles.column("position").values<double>();
      const auto v = f.particles.column("velocity").values<double>();
      for (std::size_t r = 0; r < f.particles.rows(); ++r)
        for (int a = 0; a < 2; ++a) {
          ASSERT_NEAR(v[2 * r + a], -1e-4 * x0[r][a], 1e-12) << geometry << k;
          ASSERT_NEAR(x[2 * r + a], x0[r][a] * at, 1e-9) << geometry << k;
          ASSERT_NEAR(v[2 * r + a], L * x[2 * r + a], 1e-12) << geometry << k;
        }
    }
  }
  io::LammpsSourceOptions o = options({p});
  o.rate_geometry = "mid";  // without finite differences
  EXPECT_NE(error_of([&] { io::open_lammps(o); }).find("rate_geometry applies to rates"),
            std::string::npos);
  o.rates = "finite_difference";
  o.rate_geometry = "middle";
  EXPECT_NE(error_of([&] { io::open_lammps(o); }).find("start or mid (got middle)"),
            std::string::npos);
}

TEST(OutsideDumps, ANegativeRadiusNamesTheFileFrameAndAtom) {
  const std::string frame0 =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n"
      "-0.5 0.5\nITEM: ATOMS id radius x y z\n1 0.5 1 1 0\n2 0.5 3 1 0\n";
  std::string frame1 = frame0;
  frame1.replace(frame1.find("TIMESTEP\n0"), 10, "TIMESTEP\n9");
  frame1.replace(frame1.find("2 0.5 3"), 7, "2 -0.5 3");
  const fs::path p = write("negative_radius.dump", frame0 + frame1);
  auto src = io::open_lammps(options({p}));
  src->read(0, {});
  const std::string e = error_of([&] { src->read(1, {}); });
  EXPECT_NE(e.find("negative_radius.dump:"), std::string::npos) << e;
  EXPECT_NE(e.find("(frame 1)"), std::string::npos) << e;
  EXPECT_NE(e.find("atom 2 has a negative radius"), std::string::npos) << e;
}
