// granpipe simulate starting from an existing packing (`initial: {from: FILE, frame: K}`):
// our own H5MD, real LAMMPS data files and dumps (Debian's lmp), LAMMPS reading the data file
// granpipe writes, and the answers to bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "granpipe_io/lammps_data.hpp"
#include "granpipe_io/open_source.hpp"
#include "shell.hpp"

namespace fs = std::filesystem;
using namespace granpipe;

namespace {
const std::string kBin = std::string(GRANPIPE_BINARY_DIR) + "/granpipe";
const fs::path kScenes = LAMMPS_SCENES_DIR;
using granpipe::test::sh;

fs::path work(const std::string& name) {
  return granpipe::test::scratch("granpipe_initial_packing", name);
}

/// A scene starting from `initial` (the YAML mapping's body) with a short biaxial stage.
fs::path scene(const fs::path& dir, const std::string& initial, const std::string& extra = "",
               int steps = 200) {
  const fs::path p = dir / "scene.yaml";
  std::ofstream(p) << "initial: {" << initial << "}\n"
                   << extra
                   << "material: {kn: 2.0e3, kt: 2.0e3, friction: 0.5, local_damping: 0.7}\n"
                   << "time_step: 0.1\n"
                   << "stages:\n  - {name: shear, strain: {yy: -0.001}, stress: {xx: initial}, "
                      "steps: "
                   << steps << "}\n"
                   << "output: {trajectory: out.h5, frames_every: 100, rate_interval: 10}\n";
  return p;
}

Frame read(const fs::path& file, std::int64_t k) {
  auto s = io::open_source("auto", file);
  return s->read(k < 0 ? s->info().frames + k : k, io::ColumnRequest{});
}

/// Each particle's value of a column by id, so that files with other row orders compare.
std::map<std::int64_t, std::vector<double>> by_id(const Frame& f, const char* column) {
  std::map<std::int64_t, std::vector<double>> out;
  const auto id = f.particles.column("id").values<std::int64_t>();
  const Column& c = f.particles.column(column);
  const int n = c.components();
  for (std::size_t k = 0; k < f.particles.rows(); ++k)
    out[id[k]] = std::vector<double>(c.values<double>().begin() + k * n,
                                     c.values<double>().begin() + (k + 1) * n);
  return out;
}

void expect_same(const Frame& a, const Frame& b, const char* column, double tol) {
  const auto x = by_id(a, column), y = by_id(b, column);
  ASSERT_EQ(x.size(), y.size()) << column;
  for (const auto& [id, v] : x) {
    ASSERT_TRUE(y.count(id)) << column << " id " << id;
    for (std::size_t q = 0; q < v.size(); ++q)
      EXPECT_NEAR(v[q], y.at(id)[q], tol * std::max(1.0, std::abs(v[q])))
          << column << " id " << id << " component " << q;
  }
}

}  // namespace

TEST(InitialPackingTest, OurOwnTrajectoryContinuesFromItsLastFrame) {
  const fs::path d = work("own");
  std::ofstream(d / "pack.yaml")
      << "particles: {count: 300, dimension: 2, seed: 5, solid_fraction: 0.4}\n"
         "material: {kn: 1.0e4, kt: 1.0e4, friction: 0.5, local_damping: 0.7}\n"
         "stages:\n  - {name: compaction, type: compaction, friction: 0.0, relaxation: fire, "
         "mean_stress: 5.0e-4, tolerance: 0.05, unbalanced: 2.0e-2, steps: 400000}\n"
         "output: {trajectory: packed.h5, rate_interval: 0}\n";
  ASSERT_EQ(sh(kBin + " simulate -q " + (d / "pack.yaml").string() + " --out " + d.string()).code,
            0);
  const auto r =
      sh(kBin + " simulate -q " + scene(d, "from: packed.h5, frame: -1", "", 200).string() +
         " --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Frame last = read(d / "packed.h5", -1), first = read(d / "out.h5", 0);
  // The stage's first frame is the packing as read: the same bits.
  expect_same(last, first, "position", 0);
  expect_same(last, first, "radius", 0);
  expect_same(last, first, "velocity", 0);
  EXPECT_TRUE(last.info.cell.h().isApprox(first.info.cell.h(), 0));
  // And the run went on from it.
  EXPECT_GT(read(d / "out.h5", -1).info.step, first.info.step);
}

TEST(InitialPackingTest, RealLammpsDataFilesIn2DAnd3DTilted) {
  for (const char* name : {"gran2d", "gran3d_tri"}) {
    const fs::path d = work(name);
    const bool three = std::string(name) == "gran3d_tri";
    const fs::path data = kScenes / (std::string(name) + ".data");
    const auto r =
        sh(kBin + " simulate -q " +
           scene(d, "from: " + data.string(), three ? "particles: {dimension: 3}\n" : "", 100)
               .string() +
           " --out " + d.string());
    ASSERT_EQ(r.code, 0) << name << ": " << r.out;
    const Frame want = io::read_lammps_data(data, three ? 3 : 2);
    const Frame got = read(d / "out.h5", 0);
    ASSERT_EQ(got.info.dim, three ? 3 : 2);
    expect_same(want, got, "position", 1e-15);
    expect_same(want, got, "radius", 0);
    expect_same(want, got, "velocity", 0);
    expect_same(want, got, "angular_velocity", 0);
    EXPECT_TRUE(want.info.cell.h().isApprox(got.info.cell.h(), 1e-15)) << name;
    // The reader against the file's own numbers: LAMMPS's first atom and the tilt.
    std::ifstream in(data);
    std::string line;
    while (std::getline(in, line) && line.rfind("Atoms", 0) != 0) {
      if (line.find("xy xz yz") != std::string::npos) {
        std::istringstream t(line);
        double xy, xz, yz;
        t >> xy >> xz >> yz;
        EXPECT_EQ(want.info.cell.h()(0, 1), xy);
        EXPECT_EQ(want.info.cell.h()(0, 2), xz);
        EXPECT_EQ(want.info.cell.h()(1, 2), yz);
      }
    }
    std::getline(in, line);
    std::getline(in, line);
    std::istringstream row(line);
    std::int64_t id, type;
    double diameter, density, x, y;
    row >> id >> type >> diameter >> density >> x >> y;
    const auto pos = by_id(want, "position").at(id);
    EXPECT_EQ(pos[0], x) << name;
    EXPECT_EQ(pos[1], y) << name;
    EXPECT_EQ(by_id(want, "radius").at(id)[0], diameter / 2) << name;
  }
}

TEST(InitialPackingTest, ALammpsDumpFrameAndAWrongFrameNumber) {
  const fs::path d = work("dump");
  const fs::path dump = kScenes / "gran2d.atoms.dump";
  const auto r =
      sh(kBin + " simulate -q " + scene(d, "from: " + dump.string() + ", frame: 2").string() +
         " --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.out;
  expect_same(read(dump, 2), read(d / "out.h5", 0), "position", 0);
  const fs::path e = work("dump_range");
  const fs::path s = scene(e, "from: " + dump.string() + ", frame: 40");
  const auto bad = sh(kBin + " simulate -q " + s.string() + " --out " + e.string());
  EXPECT_EQ(bad.code, 2) << bad.out;
  EXPECT_NE(bad.out.find(s.string() + ":1:"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("initial.frame 40, but the file has 6 frame(s)"), std::string::npos)
      << bad.out;
  EXPECT_FALSE(fs::exists(e / "out.h5")) << "nothing is written for a bad start";
}

TEST(InitialPackingTest, BadPackingsAreNamedWithTheirPlace) {
  const fs::path d = work("bad");
  auto run = [&](const std::string& initial, const std::string& extra = "") {
    return sh(kBin + " simulate -q " + scene(d, initial, extra).string() + " --out " + d.string());
  };
  auto write = [&](const char* name, const std::string& text) {
    std::ofstream(d / name) << text;
    return (d / name).string();
  };
  const std::string head =
      "title\n\n2 atoms\n1 atom types\n\n0 4 xlo xhi\n0 4 ylo yhi\n-0.5 0.5 zlo zhi\n\n";
  // Exit 2: the scene or its request is wrong; 3: the file cannot be read as asked.
  struct Case {
    std::string initial, extra, expect;
    int code;
  } cases[] = {
      {"from: nowhere.h5", "",
       "scene.yaml:1:17: initial.from: " + (d / "nowhere.h5").string() + ": no such file", 2},
      {"from: " + (kScenes / "gran2d.atom_style.dump").string(), "", "has no radius", 2},
      {"from: " + write("atomic.data", head + "Atoms # atomic\n\n1 1 1 1 0\n2 1 2 2 0\n"), "",
       "atomic.data:10: atom style 'atomic'", 3},
      {"from: " + write("short.data", head + "Atoms # sphere\n\n1 1 1 1 1 1 0\n"), "",
       "the Atoms section has 1 rows, the header says 2 atoms", 3},
      {"from: " + write("z.data", head + "Atoms # sphere\n\n1 1 1 1 1 1 0\n2 1 1 1 2 2 0.25\n"), "",
       "z.data:13: z = 0.25 in a 2D packing", 3},
      {"from: " + write("twice.data", head + "Atoms # sphere\n\n1 1 1 1 1 1 0\n1 1 1 1 2 2 0\n"),
       "", "twice.data:13: atom id 1 appears twice", 3},
      {"from: " +
           write("tilt.data",
                 "title\n\n2 atoms\n1 atom types\n\n0 4 xlo xhi\n0 4 ylo yhi\n-0.5 0.5 zlo "
                 "zhi\n0 0.5 0 xy xz yz\n\nAtoms # sphere\n\n1 1 1 1 1 1 0\n2 1 1 1 2 2 0\n"),
       "", "tilt.data:9: xz and yz tilts in a 2D packing", 3},
      {"from: " + write("nobox.data", "title\n\n2 atoms\n0 4 xlo xhi\n\nAtoms\n\n"), "",
       "no 'ylo yhi' line", 3},
      {"from: x.h5", "particles: {count: 10}\n",
       "scene.yaml:2:20: particles.count: the particles come from initial.from", 2},
      {"from: x.h5, frame: one", "", "scene.yaml:1:30: initial.frame", 2},
      {"from: x.h5, format: xyz", "",
       "initial.format must be auto, h5md, lammps, liggghts or lammps_data", 2},
  };
  for (const Case& c : cases) {
    const auto r = run(c.initial, c.extra);
    EXPECT_EQ(r.code, c.code) << c.initial << "\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.initial << "\n" << r.out;
  }
}

TEST(InitialPackingTest, LammpsReadsTheDataFileGranpipeWrites) {
  // granpipe's packing written as a data file, read back by granpipe and by Debian's lmp
  // (read_data, then write_dump): the same atoms, cell, velocities and spins.
  const fs::path d = work("write");
  for (const char* name : {"gran2d", "gran3d_tri"}) {
    const bool three = std::string(name) == "gran3d_tri";
    const Frame f = io::read_lammps_data(kScenes / (std::string(name) + ".data"), three ? 3 : 2);
    const fs::path ours = d / (std::string(name) + ".ours.data");
    io::write_lammps_data(ours, f, 1.0);
    const Frame back = io::read_lammps_data(ours, three ? 3 : 2);
    expect_same(f, back, "position", 1e-15);
    expect_same(f, back, "velocity", 0);
    expect_same(f, back, "angular_velocity", 0);
    EXPECT_TRUE(f.info.cell.h().isApprox(back.info.cell.h(), 0));
    std::ofstream(d / "read.in") << "units lj\ndimension " << (three ? 3 : 2)
                                 << "\natom_style sphere\nboundary p p p\nread_data "
                                 << ours.string() << "\nwrite_dump all custom "
                                 << (d / "back.dump").string()
                                 << " id radius xu yu zu vx vy vz omegax omegay omegaz modify "
                                    "sort id format float %.16g\n";
    const auto r = sh("cd " + d.string() + " && lmp -in read.in -log none -screen none");
    ASSERT_EQ(r.code, 0) << r.out;
    const Frame lmp = read(d / "back.dump", 0);
    expect_same(f, lmp, "position", 1e-14);
    expect_same(f, lmp, "radius", 1e-15);
    expect_same(f, lmp, "velocity", 1e-15);
  }
}
