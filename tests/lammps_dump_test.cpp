// LAMMPS dump reading on synthetic files: every variant and every kind of damage, with
// answers known by construction.
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "granpipe_io/lammps_source.hpp"
#include "lammps/decimal.hpp"

using namespace granpipe;
namespace fs = std::filesystem;

namespace {

fs::path dir() {
  static const fs::path d = [] {
    const fs::path p =
        fs::temp_directory_path() / ("granpipe_dump_test_" + std::to_string(getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

/// A 3D dump: `frames` frames of n atoms, ids 10, 20, ... in reversed order, positions
/// x = id/10 + 0.25 frame, y = 2, z = 3 (+ a tilt line when triclinic).
std::string make_dump(int frames, int n, bool tilt = false, const std::string& sep = "\n") {
  std::ostringstream s;
  s.precision(17);
  for (int f = 0; f < frames; ++f) {
    s << "ITEM: TIMESTEP" << sep << (3000000000LL + 100 * f) << sep << "ITEM: NUMBER OF ATOMS"
      << sep << n << sep;
    if (tilt)
      s << "ITEM: BOX BOUNDS xy xz yz pp pp ff" << sep << "-1 101 -1" << sep << "0 50 0" << sep
        << "0 50 0" << sep;
    else
      s << "ITEM: BOX BOUNDS pp pp pp" << sep << "0 100" << sep << "0 50" << sep << "0 50" << sep;
    s << "ITEM: ATOMS id type radius x y z vx c_extra" << sep;
    for (int k = n - 1; k >= 0; --k) {
      const int id = 10 * (k + 1);
      s << id << " 1 0.5 " << (id / 10.0 + 0.25 * f) << " 2 3 " << (0.1 * id) << " " << (7 * id)
        << sep;
    }
  }
  return s.str();
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = dir() / name;
  std::ofstream(p, std::ios::binary) << text;
  fs::remove(p.string() + ".gpidx");
  return p;
}

std::unique_ptr<io::TrajectorySource> open(const fs::path& p, int dim = 3) {
  io::LammpsSourceOptions o;
  o.atoms = {p.string()};
  o.dimension = dim;
  o.detect_contacts = false;
  return io::open_lammps(o);
}

std::string error_reading(const fs::path& p, std::int64_t frame) {
  try {
    auto s = open(p);
    s->read(frame, {});
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(LammpsDumpTest, ReadsSortedByIdWithExtrasAndBigTimesteps) {
  auto s = open(write("basic.dump", make_dump(3, 5)));
  ASSERT_EQ(s->info().frames, 3);
  const Frame f = s->read(2, {});
  EXPECT_EQ(f.info.step, 3000000200LL);  // above 2^31
  const auto id = f.particles.column("id").values<std::int64_t>();
  EXPECT_EQ(std::vector<std::int64_t>(id.begin(), id.end()),
            (std::vector<std::int64_t>{10, 20, 30, 40, 50}));
  EXPECT_DOUBLE_EQ(f.particles.column("position").values<double>()[3 * 4], 5.5);
  EXPECT_DOUBLE_EQ(f.particles.column("c_extra").values<double>()[1], 140.0);
  EXPECT_EQ(f.particles.column("type").values<std::int32_t>()[0], 1);
  EXPECT_TRUE(fs::exists(dir() / "basic.dump.gpidx")) << "the index is persisted";
  // The persisted index is used again, and rebuilt when the file changes.
  EXPECT_EQ(open(dir() / "basic.dump")->info().frames, 3);
  {  // one frame more, 1000 steps on
    std::string more = make_dump(1, 5);
    more.replace(more.find("3000000000"), 10, "3000001000");
    std::ofstream(dir() / "basic.dump", std::ios::app) << more;
  }
  EXPECT_EQ(open(dir() / "basic.dump")->info().frames, 4);
}

TEST(LammpsDumpTest, AnyAtomOrderGivesTheSameFrame) {
  const std::string text = make_dump(1, 50);
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::mt19937 rng(4);
  std::shuffle(lines.begin() + 9, lines.end(), rng);
  std::string shuffled;
  for (const auto& l : lines) shuffled += l + "\n";
  const Frame a = open(write("ordered.dump", text))->read(0, {});
  const Frame b = open(write("shuffled.dump", shuffled))->read(0, {});
  for (const char* c :
       {"id", "position", "vx", "c_extra"})  // vx alone is no velocity vector: kept by name
    EXPECT_EQ(0, std::memcmp(a.particles.column(c).data(), b.particles.column(c).data(),
                             a.particles.column(c).size_bytes()))
        << c;
}

// Ids 1..N (LAMMPS's own) in any order are placed by id, without a sort; ids with gaps are
// sorted. Both give the frame in id order, and both refuse a duplicate.
TEST(LammpsDumpTest, DenseAndSparseIdsInAnyOrderAndTheirDuplicates) {
  auto dump = [](const std::vector<std::int64_t>& ids) {
    std::string s = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n" + std::to_string(ids.size()) +
                    "\nITEM: BOX BOUNDS pp pp pp\n0 1000\n0 9\n0 9\nITEM: ATOMS id x y z\n";
    for (std::int64_t id : ids) s += std::to_string(id) + " " + std::to_string(id) + " 1 2\n";
    return s;
  };
  std::mt19937 rng(12);
  for (const std::int64_t gap : {1, 7}) {  // dense (1..N), sparse (every 7th)
    std::vector<std::int64_t> ids(300);
    for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = 5 + gap * static_cast<std::int64_t>(k);
    std::shuffle(ids.begin(), ids.end(), rng);
    const Frame f = open(write("ids.dump", dump(ids)))->read(0, {});
    const auto id = f.particles.column("id").values<std::int64_t>();
    const auto x = f.particles.column("position").values<double>();
    for (std::size_t k = 0; k < id.size(); ++k) {
      ASSERT_EQ(id[k], 5 + gap * static_cast<std::int64_t>(k)) << "gap " << gap;
      ASSERT_EQ(x[3 * k], static_cast<double>(id[k])) << "gap " << gap;  // the row moved whole
    }
    ids[100] = ids[200];
    const std::string e = error_reading(write("dup_ids.dump", dump(ids)), 0);
    EXPECT_NE(e.find("duplicate atom id " + std::to_string(ids[200])), std::string::npos)
        << "gap " << gap << ": " << e;
  }
}

TEST(LammpsDumpTest, RestrictedTriclinicBoundsBecomeTheBox) {
  // Bounding box x [-1, 101] with xy = -1, xz = 0: xlo = -1 - min(0,-1) = 0, xhi = 101 - 0.
  const Frame f = open(write("tri.dump", make_dump(1, 2, true)))->read(0, {});
  EXPECT_DOUBLE_EQ(f.info.cell.h()(0, 0), 101.0);
  EXPECT_DOUBLE_EQ(f.info.cell.h()(0, 1), -1.0);
  EXPECT_DOUBLE_EQ(f.info.cell.origin()[0], 0.0);
  EXPECT_FALSE(f.info.cell.periodic(2)) << "ff is not periodic";
}

TEST(LammpsDumpTest, GeneralTriclinicAbcOriginAndOldBoxesWithoutFlags) {
  const std::string abc =
      "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS abc origin pp pp pp\n"
      "10 0 0 1\n2 9 0 2\n1 1 8 3\nITEM: ATOMS id xs ys zs\n1 0.5 0.5 0.5\n";
  const Frame f = open(write("abc.dump", abc))->read(0, {});
  EXPECT_DOUBLE_EQ(f.info.cell.h()(0, 1), 2.0);  // b = (2, 9, 0) is the second column
  EXPECT_DOUBLE_EQ(f.info.cell.h()(2, 2), 8.0);
  const auto x = f.particles.column("position").values<double>();
  EXPECT_DOUBLE_EQ(x[0], 1 + 0.5 * (10 + 2 + 1));  // origin + h s
  EXPECT_DOUBLE_EQ(x[1], 2 + 0.5 * (0 + 9 + 1));
  const std::string old =
      "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS\n0 1\n0 1\n0 1\nITEM: ATOMS "
      "id x y z\n1 0.5 0.5 0.5\n";
  EXPECT_TRUE(open(write("old.dump", old))->read(0, {}).info.cell.periodic(0));
}

TEST(LammpsDumpTest, UnitsTimeBlankCommentAndCrlfLinesAreTolerated) {
  std::string text = make_dump(2, 3);
  text = "ITEM: UNITS\nlj\nITEM: TIME\n12.5\n" + text;
  // A blank line and a comment inside the atoms block of frame 0.
  text.insert(text.find("\n", text.find("ITEM: ATOMS")) + 1, "\n# a comment\n");
  auto s = open(write("tolerant.dump", text));
  ASSERT_EQ(s->info().frames, 2);
  EXPECT_DOUBLE_EQ(s->read(0, {}).info.time, 12.5);
  EXPECT_EQ(s->read(0, {}).particles.rows(), 3u);
  auto c = open(write("crlf.dump", make_dump(2, 3, false, "\r\n")));
  ASSERT_EQ(c->info().frames, 2);
  EXPECT_DOUBLE_EQ(c->read(1, {}).particles.column("c_extra").values<double>()[2], 210.0);
}

TEST(LammpsDumpTest, ACutAtAnyByteYieldsEveryCompleteFrameAndNamesTheDamage) {
  const std::string text = make_dump(4, 6);
  auto whole = open(write("whole.dump", text));
  std::vector<std::size_t> frame_ends;
  for (std::size_t p = text.find("ITEM: TIMESTEP", 1); p != std::string::npos;
       p = text.find("ITEM: TIMESTEP", p + 1))
    frame_ends.push_back(p);
  frame_ends.push_back(text.size());
  std::mt19937 rng(9);
  std::uniform_int_distribution<std::size_t> cut(1, text.size() - 1);
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t at = cut(rng);
    const fs::path p = write("cut.dump", text.substr(0, at));
    std::size_t complete = 0;
    while (complete < frame_ends.size() && frame_ends[complete] <= at) ++complete;
    const bool exact_boundary =
        std::find(frame_ends.begin(), frame_ends.end(), at) != frame_ends.end();
    if (complete == 0) {  // nothing to keep: opening is the error, and names the cut
      const std::string e = error_reading(p, 0);
      EXPECT_NE(e.find("cut.dump:"), std::string::npos) << e;
      EXPECT_NE(e.find("(frame 0)"), std::string::npos) << e;
      EXPECT_NE(e.find("byte "), std::string::npos) << e;
      EXPECT_NE(e.find("no frame before it is complete"), std::string::npos) << e;
      continue;
    }
    auto s = open(p);
    ASSERT_EQ(s->info().frames, static_cast<std::int64_t>(complete + (exact_boundary ? 0 : 1)))
        << "cut at " << at;
    for (std::size_t k = 0; k < complete; ++k) {
      const Frame a = s->read(static_cast<std::int64_t>(k), {}),
                  b = whole->read(static_cast<std::int64_t>(k), {});
      ASSERT_EQ(0, std::memcmp(a.particles.column("position").data(),
                               b.particles.column("position").data(),
                               b.particles.column("position").size_bytes()))
          << "cut at " << at << " frame " << k;
    }
    if (!exact_boundary) {
      const std::string e = error_reading(p, static_cast<std::int64_t>(complete));
      EXPECT_NE(e.find("cut.dump:"), std::string::npos) << e;  // file and line
      EXPECT_NE(e.find("(frame " + std::to_string(complete) + ")"), std::string::npos)
          << e;                                            // frame
      EXPECT_NE(e.find("byte "), std::string::npos) << e;  // byte offset
      EXPECT_TRUE(e.find("truncated") != std::string::npos ||
                  e.find("expected") != std::string::npos)
          << e;
    }
  }
}

TEST(LammpsDumpTest, MalformedLinesNameFileLineColumnAndWhatWasExpected) {
  const std::string good = make_dump(3, 4);
  auto with = [&](const std::string& from, const std::string& to, std::size_t nth = 1) {
    std::string t = good;
    std::size_t p = 0;
    for (std::size_t k = 0; k < nth; ++k) p = t.find(from, k ? p + 1 : 0);
    return t.replace(p, from.size(), to);
  };
  // Frame 0's first atom line (id 40) is line 10, after 9 header lines.
  std::string e = error_reading(write("token.dump", with("40 1 0.5", "40 1 abc", 1)), 0);
  EXPECT_NE(e.find("token.dump:10 (frame 0)"), std::string::npos) << e;
  EXPECT_NE(e.find("column 'radius': expected a number, got 'abc'"), std::string::npos) << e;
  auto s = open(dir() / "token.dump");
  EXPECT_NO_THROW(s->read(1, {})) << "a bad frame does not shift or spoil the next";
  e = error_reading(write("count.dump", with(" 2 3 ", " 2 ", 6)), 1);
  EXPECT_NE(e.find("values, the header names 8 columns"), std::string::npos) << e;
  EXPECT_NE(e.find("(frame 1)"), std::string::npos) << e;
  e = error_reading(write("nan.dump", with(" 2 3 ", " nan 3 ", 2)), 0);
  EXPECT_NE(e.find("column 'y' is not finite ('nan')"), std::string::npos) << e;
  e = error_reading(write("inf.dump", with(" 2 3 ", " 2 inf ", 2)), 0);
  EXPECT_NE(e.find("column 'z' is not finite"), std::string::npos) << e;
  e = error_reading(write("dup.dump", with("\n30 1", "\n20 1")), 0);
  EXPECT_NE(e.find("duplicate atom id 20"), std::string::npos) << e;
  // The same in a dump already in id order (the reader's no-sort path).
  e = error_reading(write("dup_sorted.dump",
                          "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n"
                          "0 9\n0 9\n0 9\nITEM: ATOMS id x y z\n1 1 1 1\n2 2 2 2\n2 3 3 3\n"),
                    0);
  EXPECT_NE(e.find("duplicate atom id 2"), std::string::npos) << e;
  e = error_reading(write("noid.dump", with("ITEM: ATOMS id type", "ITEM: ATOMS ident type", 1)),
                    0);
  EXPECT_NE(e.find("no 'id' column"), std::string::npos) << e;
  e = error_reading(write("box.dump", with("0 100", "0 lots")), 0);
  EXPECT_NE(e.find("expected a number for a box bound, got 'lots'"), std::string::npos) << e;
  e = error_reading(write("empty.dump", ""), 0);
  EXPECT_NE(e.find("no frame in the dump"), std::string::npos) << e;
  e = error_reading(write("garbage.dump", "hello world\n"), 0);
  EXPECT_NE(e.find("expected an 'ITEM:' line, got 'hello world'"), std::string::npos) << e;
}

TEST(LammpsDumpTest, ContactDumpsMustShareTheAtomDumpsSteps) {
  const fs::path atoms = write("join.atoms.dump", make_dump(2, 3));
  const std::string contacts =
      "ITEM: TIMESTEP\n3000000000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp pp pp\n0 100\n0 "
      "50\n0 50\n"
      "ITEM: ENTRIES c_1 c_2 c_f\n10 20 -1.5\n";
  const fs::path c = write("join.contacts.dump", contacts);
  io::LammpsSourceOptions o;
  o.atoms = {atoms.string()};
  o.contacts = {c.string()};
  o.dimension = 3;
  o.has_contact_columns = true;
  o.contact_columns.id1 = "c_1";
  o.contact_columns.id2 = "c_2";
  auto s = io::open_lammps(o);
  const Frame f0 = s->read(0, {});
  ASSERT_TRUE(f0.contacts);
  EXPECT_EQ(f0.contacts->rows(), 1u);
  EXPECT_EQ(f0.contacts->column("j").values<std::int64_t>()[0], 1);  // id 20 is row 1
  try {
    s->read(1, {});
    FAIL() << "step 3000000100 has no contact frame";
  } catch (const FileIOError& e) {
    EXPECT_NE(std::string(e.what()).find("has no frame at step 3000000100"), std::string::npos)
        << e.what();
  }
  // A contact naming an atom the frame lacks.
  std::string bad_text = contacts;
  bad_text.replace(bad_text.find("10 20 -1.5"), 10, "10 99 -1.5");
  const fs::path bad = write("bad.contacts.dump", bad_text);
  o.contacts = {bad.string()};
  try {
    io::open_lammps(o)->read(0, {});
    FAIL();
  } catch (const FileIOError& e) {
    EXPECT_NE(std::string(e.what()).find("atoms 99 and 10 at step 3000000000: atom 99 is not in"),
              std::string::npos)
        << e.what();
  }
}

TEST(LammpsDumpTest, PeculiarVelocitiesGetTheCellsAffineFieldBack) {
  // The box [0, Lx(t)] x [0, 10] x [0, 10] grows linearly, Lx = 10 (1 + 0.01 t) with t = 0.1
  // per 100 steps; a particle at x with zero peculiar velocity moves with the field:
  // v = L x, L_xx = Ldot_x / Lx.
  std::string text;
  for (int f = 0; f < 3; ++f) {
    const double t = 0.1 * f, lx = 10 * (1 + 0.01 * t);
    text += "ITEM: TIMESTEP\n" + std::to_string(100 * f) +
            "\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 " + std::to_string(lx) +
            "\n0 10\n0 10\nITEM: ATOMS id x y z vx vy vz\n1 4 5 5 0 0.25 0\n";
  }
  io::LammpsSourceOptions o;
  o.atoms = {write("peculiar.dump", text).string()};
  o.dimension = 3;
  o.timestep = 0.001;
  o.velocity = "peculiar";
  o.detect_contacts = false;
  auto s = io::open_lammps(o);
  ASSERT_TRUE(s->info().has_cell_velocity_gradient);
  const Frame f = s->read(1, {});
  const double lx = 10 * (1 + 0.01 * 0.1), ldot = 10 * 0.01;
  const auto v = f.particles.column("velocity").values<double>();
  EXPECT_NEAR(v[0], ldot / lx * 4, 1e-6);  // std::to_string keeps 6 decimals of the box
  EXPECT_NEAR(v[1], 0.25, 1e-12);
  EXPECT_NEAR(v[2], 0.0, 1e-12);
  o.velocity = "total";
  EXPECT_DOUBLE_EQ(io::open_lammps(o)->read(1, {}).particles.column("velocity").values<double>()[0],
                   0.0);
}

// The fast integer path gives from_chars's value or declines.
TEST(Decimal, FastIntegersAgreeWithFromChars) {
  for (const char* s : {"0", "-0", "7", "-42", "12345678", "123456789", "-987654321012345678",
                        "00000000000000012"}) {
    std::int64_t a = 1, b = 2;
    const char* e = s + std::strlen(s);
    ASSERT_EQ(granpipe::io::lammps::fast_int(s, e, a), e) << s;
    std::from_chars(s, e, b);
    EXPECT_EQ(a, b) << s;
  }
  for (const char* s : {"", "-", "x1", "1234567890123456789"}) {
    std::int64_t a = 0;
    EXPECT_EQ(granpipe::io::lammps::fast_int(s, s + std::strlen(s), a), nullptr) << s;
  }
  const char line[] = "10816 1 2.5\n";
  std::int64_t a = 0;
  EXPECT_EQ(granpipe::io::lammps::fast_int(line, line + 12, a), line + 5);
  EXPECT_EQ(a, 10816);
}

// The fast decimal path must give the very double from_chars gives, or decline.
TEST(Decimal, FastPathAgreesWithFromCharsBitForBit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(-1, 1);
  std::uniform_int_distribution<int> ex(-30, 30), prec(1, 17);
  std::size_t fast = 0;
  for (int k = 0; k < 200000; ++k) {
    char buf[64];
    const double x = mant(rng) * std::pow(10.0, ex(rng));
    const int n = std::snprintf(buf, sizeof buf, (k % 3 == 0) ? "%.*e" : "%.*g", prec(rng), x);
    double a = 0, b = 0;
    const char* end = granpipe::io::lammps::fast_double(buf, buf + n, a);
    const auto r = std::from_chars(buf, buf + n, b);
    ASSERT_EQ(r.ec, std::errc()) << buf;
    if (!end) continue;
    ++fast;
    ASSERT_EQ(end, buf + n) << buf;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(a), std::bit_cast<std::uint64_t>(b)) << buf;
    // The same number inside a line, with text after it: the eight-byte reads see past the
    // number and must stop at its end.
    std::memcpy(buf + n, " 7.5 12345678\n", 15);
    double c = 0;
    ASSERT_EQ(granpipe::io::lammps::fast_double(buf, buf + n + 14, c), buf + n) << buf;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(c), std::bit_cast<std::uint64_t>(b)) << buf;
  }
  EXPECT_GT(fast, 100000u);  // most %g output takes the fast path
  for (const char* s : {"0", "-0", "1.", ".5", "007.25", "1e+05", "1E-22", "9007199254740992",
                        "-12.345678", "0.0000000000000001234"}) {
    double a = 0, b = 0;
    const char* e = s + std::strlen(s);
    ASSERT_EQ(granpipe::io::lammps::fast_double(s, e, a), e) << s;
    std::from_chars(s, e, b);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a), std::bit_cast<std::uint64_t>(b)) << s;
  }
  // Declined: left to from_chars (which accepts or refuses them).
  for (const char* s : {"inf", "nan", "", "-", ".", "1e", "1e400", "9007199254740993",
                        "12345678901234567890", "1e23", "0.000000000000000000001234"}) {
    double a = 0;
    EXPECT_EQ(granpipe::io::lammps::fast_double(s, s + std::strlen(s), a), nullptr) << s;
  }
}

// rates: finite_difference pairs each frame with the one rate_interval steps later; the
// frames of make_dump are 100 steps apart and move x by 0.25 per frame.
TEST(LammpsDumpTest, FiniteDifferenceRatesPairFramesByStep) {
  const fs::path p = write("pairs.dump", make_dump(4, 3));
  io::LammpsSourceOptions o;
  o.atoms = {p.string()};
  o.timestep = 0.01;
  o.rates = "finite_difference";
  o.rate_interval = 200;  // frames 0-2 and 1-3
  auto s = io::open_lammps(o);
  ASSERT_EQ(s->info().frames, 2);
  for (std::int64_t k = 0; k < 2; ++k) {
    const Frame f = s->read(k, {});
    EXPECT_EQ(f.info.step, 3000000000LL + 100 * k);
    EXPECT_EQ(s->read_info(k).step, f.info.step);
    EXPECT_EQ(f.info.rates, RateSource::kFiniteDifference);
    EXPECT_EQ(f.info.rate_steps, 200);
    const auto v = f.particles.column("velocity").values<double>();
    ASSERT_EQ(f.info.dim, 2);  // every z is 3: read as 2D
    for (std::size_t r = 0; r < f.particles.rows(); ++r) {
      EXPECT_NEAR(v[2 * r], 0.5 / 2.0, 1e-12);  // 0.5 in 200 steps of 0.01
      EXPECT_EQ(v[2 * r + 1], 0.0);
    }
    // A fixed box would have its mean field fitted to the velocities, but these particles lie
    // on one line (y = 2), across which no gradient can be known.
    EXPECT_EQ(f.info.mean_field, MeanFieldSource::kNone);
    EXPECT_FALSE(f.info.mean_velocity_gradient);
  }
  o.rate_interval = 150;
  try {
    io::open_lammps(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no frame has such a partner; the dump's steps: "
                                         "3000000000 3000000100"),
              std::string::npos)
        << e.what();
  }
  o.rates = "velocity";
  auto plain = io::open_lammps(o);
  EXPECT_EQ(plain->info().frames, 4);
  // make_dump writes vx alone: no velocity vector, so no rates without finite differences.
  EXPECT_EQ(plain->read(0, {}).info.rates, RateSource::kNone);
  EXPECT_EQ(plain->info().rates, "none");
}

// Frames larger than the reader's 1 MiB window stream through it: the atoms and the joined
// contacts come out whole, from a plain file and from a .gz alike, and a bad value far into
// a frame is named by its line and byte, as in a small one.
TEST(LammpsDumpTest, FramesLargerThanTheWindowStreamThroughIt) {
  const int n = 40000;  // about 1.8 MB a frame
  const std::string text = make_dump(3, n);
  std::ostringstream contacts;
  contacts.precision(17);
  for (int f = 0; f < 3; ++f) {
    contacts << "ITEM: TIMESTEP\n"
             << (3000000000LL + 100 * f) << "\nITEM: NUMBER OF ENTRIES\n"
             << n - 1 << "\nITEM: BOX BOUNDS pp pp pp\n0 100\n0 50\n0 50\n"
             << "ITEM: ENTRIES c_1 c_2 c_fx c_fy c_fz\n";
    for (int k = 0; k < n - 1; ++k)
      contacts << 10 * (k + 1) << " " << 10 * (k + 2) << " " << 0.001 * k << " " << -1.5 * f
               << " 0.123456789\n";
  }
  ASSERT_GT(contacts.str().size(), std::size_t{3} << 20);
  const fs::path atoms = write("window.atoms.dump", text);
  const fs::path joined = write("window.contacts.dump", contacts.str());
  ASSERT_EQ(std::system(("gzip -kf " + atoms.string()).c_str()), 0);
  for (const std::string& name : {atoms.string(), atoms.string() + ".gz"}) {
    io::LammpsSourceOptions o;
    o.atoms = {name};
    o.contacts = {joined.string()};
    o.dimension = 3;
    o.has_contact_columns = true;
    o.contact_columns.id1 = "c_1";
    o.contact_columns.id2 = "c_2";
    o.contact_columns.force = {"c_fx", "c_fy", "c_fz"};
    auto s = io::open_lammps(o);
    ASSERT_EQ(s->info().frames, 3) << name;
    for (std::int64_t f = 0; f < 3; ++f) {
      const Frame fr = s->read(f, {});
      const auto ids = fr.particles.column("id").values<std::int64_t>();
      const auto x = fr.particles.column("position").values<double>();
      const auto extra = fr.particles.column("c_extra").values<double>();
      ASSERT_EQ(ids.size(), static_cast<std::size_t>(n)) << name;
      for (int r = 0; r < n; ++r) {
        const int id = 10 * (r + 1);  // in id order, though written reversed
        ASSERT_EQ(ids[r], id) << name << " frame " << f;
        ASSERT_EQ(x[3 * r], id / 10.0 + 0.25 * static_cast<double>(f)) << name << " row " << r;
        ASSERT_EQ(extra[r], 7 * id) << name << " row " << r;
      }
      ASSERT_TRUE(fr.contacts);
      ASSERT_EQ(fr.contacts->rows(), static_cast<std::size_t>(n - 1));
      const auto force = fr.contacts->column("force").values<double>();
      const auto i = fr.contacts->column("i").values<std::int64_t>();
      // The dump lists the force on id1 (i); granpipe's is the force i exerts on j.
      for (int k = 0; k < n - 1; ++k) {
        ASSERT_EQ(i[k], k) << "contact " << k;
        ASSERT_EQ(force[3 * k], -0.001 * k) << "contact " << k;
        ASSERT_EQ(force[3 * k + 1], 1.5 * static_cast<double>(f)) << "contact " << k;
      }
    }
  }
  // A bad value 1.5 MB into frame 1: the line and byte of the file are named.
  std::string bad = text;
  const std::size_t frame1 = bad.find("ITEM: TIMESTEP", 1);
  const std::size_t at = bad.find("\n100 1 0.5", frame1) + 1;  // atom 100, near frame 1's end
  ASSERT_GT(at - frame1, std::size_t{1} << 20);
  bad.replace(bad.find(" 2 3 ", at), 5, " 2 z ");
  const std::string e = error_reading(write("window.bad.dump", bad), 1);
  const auto line =
      1 + std::count(bad.begin(), bad.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  EXPECT_NE(e.find("window.bad.dump:" + std::to_string(line) + " (frame 1)"), std::string::npos)
      << e << "\nexpected line " << line;
  EXPECT_NE(e.find("(byte " + std::to_string(at) + ")"), std::string::npos) << e;
  EXPECT_NE(e.find("column 'z': expected a number, got 'z'"), std::string::npos) << e;
}
