// granpipe run on real LAMMPS output, through the binary.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "shell.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kBin = std::string(GRANPIPE_BINARY_DIR) + "/granpipe";
const fs::path kScenes = LAMMPS_SCENES_DIR;

using granpipe::test::sh;
fs::path work(const std::string& name) {
  return granpipe::test::scratch("granpipe_cli_lammps", name);
}
std::string pipeline(const fs::path& dir, const std::string& source) {
  const fs::path p = dir / "pipeline.yaml";
  std::ofstream(p) << "source:\n"
                   << source
                   << "nodes:\n  coordination: {plugin: coordination, params: {min_contacts: 1}}\n"
                   << "output: {dir: " << (dir / "out").string() << ", want: [coordination]}\n";
  return p.string();
}
const char* kContactColumns =
    "  contact_columns:\n    id1: \"c_ppl[1]\"\n    id2: \"c_ppl[2]\"\n"
    "    force: [\"c_pl[2]+c_pl[5]\", \"c_pl[3]+c_pl[6]\"]\n    force_on: id1\n";
}  // namespace

TEST(CliLammpsTest, ReanalysesADumpWithItsContactDump) {
  const fs::path d = work("run");
  const auto r =
      sh(kBin + " run -q " +
         pipeline(d, "  format: lammps\n  atoms: " + (kScenes / "gran2d.atoms.dump").string() +
                         "\n  contacts: " + (kScenes / "gran2d.contacts.dump").string() +
                         "\n  dimension: 2\n  timestep: 0.001\n" + kContactColumns));
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream csv(d / "out/series/coordination.csv");
  std::string header, line;
  std::getline(csv, header);
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 6);
  const auto inspect = sh(kBin + " inspect " + (kScenes / "gran3d.atoms.dump.gz").string());
  EXPECT_EQ(inspect.code, 0) << inspect.out;
  EXPECT_NE(inspect.out.find("dimension: 3"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("contacts: yes"), std::string::npos) << "detected from geometry";
}

TEST(CliLammpsTest, ADamagedDumpKeepsTheFramesBeforeItAndExits3) {
  const fs::path d = work("damaged");
  std::ifstream in(kScenes / "gran2d.atoms.dump");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::size_t third = text.find(
      "ITEM: TIMESTEP", text.find("ITEM: TIMESTEP", text.find("ITEM: TIMESTEP", 1) + 1) + 1);
  text.resize(third + (text.size() - third) / 5);  // cut inside frame 3
  std::ofstream(d / "cut.dump") << text;
  const auto r = sh(kBin + " run -j 1 " +
                    pipeline(d, "  format: lammps\n  atoms: cut.dump\n  dimension: 2\n"));
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("cut.dump:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(frame 3)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("kept 3 finished frame(s)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d / "out/results.h5"));
}

TEST(CliLammpsTest, AMissingColumnNamesItAndTheMeasure) {
  const fs::path d = work("missing");
  std::ofstream(d / "nocontacts.dump")
      << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
         "ITEM: ATOMS id x y z\n1 0.5 0.5 0.5\n";
  const auto r = sh(kBin + " run " + pipeline(d, "  format: lammps\n  atoms: nocontacts.dump\n"));
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("node 'coordination' (plugin 'coordination') needs the frame's contacts"),
            std::string::npos)
      << r.out;
  const auto bad =
      sh(kBin + " run " +
         pipeline(d, "  format: lammps\n  atoms: nocontacts.dump\n  velocty: total\n"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(
      bad.out.find("unknown key 'velocty' in source (format lammps) (did you mean 'velocity'?)"),
      std::string::npos)
      << bad.out;
}
