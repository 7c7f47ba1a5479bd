// The frame record (results/.partial/frame_*.gpf): its checksum against xxHash's published
// values, a round trip of everything it holds (columns larger than the write buffer, empty
// ones, a failed node), and every way a file on disk can be wrong (a byte changed anywhere, cut
// anywhere, another version) refused with the file's name rather than read or crashed on.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <string>

#include "frame_record.hpp"
#include "xxh64.hpp"

namespace fs = std::filesystem;
using namespace granpipe;

namespace {

std::uint64_t xxh64(const std::string& s) {
  Xxh64 h;
  h.update(s.data(), s.size());
  return h.digest();
}

fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("granpipe_frame_record_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void spill(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

struct Sample {
  FrameInfo info;
  std::vector<std::int64_t> ids;
  OutputTables ok, failed;
  std::vector<NodeRecordView> views;
};

// A frame of `n` particles: one node with a particle table of every dtype and a frame table, one
// node that failed.
Sample sample(std::size_t n) {
  Sample s;
  s.info.index = 7;
  s.info.step = 123456;
  s.info.time = 0.25;
  s.info.dim = 2;
  Eigen::Matrix3d h = Eigen::Matrix3d::Identity();
  h(0, 0) = 104.2;
  h(1, 1) = 98.5;
  h(0, 1) = 1.5;
  s.info.cell = Cell(2, h, Eigen::Vector3d(-3, 1e6, 0), {true, true, false});
  Eigen::Matrix3d L = Eigen::Matrix3d::Zero();
  L(1, 1) = -1e-4;
  L(0, 0) = 5e-5;
  s.info.cell_velocity_gradient = L;
  s.info.mean_velocity_gradient = 0.5 * L;
  s.info.rates = RateSource::kFiniteDifference;
  s.info.rate_steps = 450;
  s.ids.resize(n);
  std::iota(s.ids.begin(), s.ids.end(), 1000);
  Table particles(RowKind::kParticle, n, 2);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double& v : particles.add_values<double>("stress", Shape::kTensor)) v = u(rng);
  auto k = particles.add_values<std::int32_t>("k");
  for (std::size_t i = 0; i < n; ++i) k[i] = static_cast<std::int32_t>(i % 9) - 4;
  auto big = particles.add_values<std::int64_t>("big");
  for (std::size_t i = 0; i < n; ++i) big[i] = static_cast<std::int64_t>(rng());
  auto flag = particles.add_values<std::uint8_t>("flag");
  for (std::size_t i = 0; i < n; ++i) flag[i] = static_cast<std::uint8_t>(i % 3 == 0);
  s.ok.set("particles", std::move(particles));
  Table frame(RowKind::kFrame, 1, 2);
  frame.add_values<double>("mean")[0] = 3.95;
  s.ok.set("scalars", std::move(frame));
  s.ok.set("empty", Table(RowKind::kPair, 0, 2));
  s.views.push_back({"stress",
                     "particle_stress 1.0.0 abc",
                     "",
                     &s.ok,
                     {"particles", "scalars", "empty"},
                     {0.0123, 4096}});
  s.views.push_back(
      {"broken", "probe 0.1 def", "node 'broken' failed on frame 7: NaN", nullptr, {}, {0.5, -1}});
  return s;
}

template <class T>
void expect_same_column(const Table& a, const Table& b, const std::string& name) {
  const Column* x = a.find(name);
  const Column* y = b.find(name);
  ASSERT_TRUE(x && y) << name;
  EXPECT_EQ(x->shape(), y->shape()) << name;
  EXPECT_EQ(x->components(), y->components()) << name;
  const auto xv = x->values<T>();
  const auto yv = y->values<T>();
  ASSERT_EQ(xv.size(), yv.size()) << name;
  EXPECT_TRUE(std::equal(xv.begin(), xv.end(), yv.begin())) << name;
}

fs::path written(const Sample& s, const std::string& name) {
  const fs::path p = scratch(name);
  write_frame_record(p, 5, s.info, s.ids, 0.031, s.views);
  return p;
}

}  // namespace

// xxHash's own test values (XXH64, seed 0), and the same digest however the bytes are split.
TEST(FrameRecord, TheChecksumIsXxh64) {
  EXPECT_EQ(xxh64(""), 0xEF46DB3751D8E999ull);
  EXPECT_EQ(xxh64("a"), 0xD24EC4F1A98C6E5Bull);
  EXPECT_EQ(xxh64("abc"), 0x44BC2CF5AD770999ull);
  EXPECT_EQ(xxh64("abcdefghijklmnopqrstuvwxyz12345"), 0x467605901B01D6F6ull);          // 31 bytes
  EXPECT_EQ(xxh64("Nobody inspects the spammish repetition"), 0xFBCEA83C8A378BF1ull);  // 39

  std::mt19937_64 rng(11);
  std::string bytes(5000, '\0');
  for (char& c : bytes) c = static_cast<char>(rng());
  const std::uint64_t whole = xxh64(bytes);
  for (int trial = 0; trial < 50; ++trial) {
    Xxh64 h;
    for (std::size_t at = 0; at < bytes.size();) {
      const std::size_t n = std::min<std::size_t>(rng() % 70, bytes.size() - at);
      h.update(bytes.data() + at, n);
      at += n;
    }
    EXPECT_EQ(h.digest(), whole) << "split " << trial;
  }
}

// Columns above the write buffer (1 MiB) and the direct-transfer size (64 KiB), small ones
// that go through the buffer, an empty table and a failed node all come back as written.
TEST(FrameRecord, WhatIsWrittenIsReadBack) {
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, std::size_t{300000}}) {
    const Sample s = sample(n);
    const fs::path p = written(s, "round_trip.gpf");
    const FrameRecordData d = read_frame_record(p);
    EXPECT_EQ(d.position, 5);
    EXPECT_EQ(d.info.index, 7);
    EXPECT_EQ(d.info.step, 123456);
    EXPECT_EQ(d.info.time, 0.25);
    EXPECT_EQ(d.info.dim, 2);
    EXPECT_EQ(d.info.cell.h(), s.info.cell.h());
    EXPECT_EQ(d.info.cell.origin(), s.info.cell.origin());
    EXPECT_FALSE(d.info.cell.periodic(2));
    EXPECT_EQ(*d.info.cell_velocity_gradient, *s.info.cell_velocity_gradient);
    EXPECT_EQ(*d.info.mean_velocity_gradient, *s.info.mean_velocity_gradient);
    EXPECT_EQ(d.info.rates, RateSource::kFiniteDifference);
    EXPECT_EQ(d.info.rate_steps, 450);
    EXPECT_EQ(d.ids, s.ids);
    EXPECT_EQ(d.read_seconds, 0.031);
    EXPECT_TRUE(d.write_seconds >= 0 && d.write_seconds < 60) << d.write_seconds;
    ASSERT_EQ(d.nodes.size(), 2u);
    const NodeRecord& a = d.nodes[0];
    EXPECT_EQ(a.node, "stress");
    EXPECT_EQ(a.build, "particle_stress 1.0.0 abc");
    EXPECT_TRUE(a.failure.empty());
    EXPECT_EQ(a.cost.seconds, 0.0123);
    EXPECT_EQ(a.cost.peak_bytes, 4096);
    const Table* t = a.tables.find("particles");
    ASSERT_TRUE(t);
    EXPECT_EQ(t->rows(), n);
    EXPECT_EQ(t->row_kind(), RowKind::kParticle);
    const Table& want = *s.ok.find("particles");
    expect_same_column<double>(*t, want, "stress");
    expect_same_column<std::int32_t>(*t, want, "k");
    expect_same_column<std::int64_t>(*t, want, "big");
    expect_same_column<std::uint8_t>(*t, want, "flag");
    ASSERT_TRUE(a.tables.find("scalars"));
    EXPECT_EQ(a.tables.find("scalars")->find("mean")->values<double>()[0], 3.95);
    ASSERT_TRUE(a.tables.find("empty"));
    EXPECT_EQ(a.tables.find("empty")->rows(), 0u);
    const NodeRecord& b = d.nodes[1];
    EXPECT_EQ(b.failure, "node 'broken' failed on frame 7: NaN");
    EXPECT_EQ(b.cost.peak_bytes, -1);
    EXPECT_TRUE(b.tables.all().empty());
  }
}

// One byte changed anywhere (the header, a length, a column's values, the checksum), the file
// cut anywhere, bytes appended, or a record of the last version: a FileIOError naming the file,
// never a record, a crash or a huge allocation (run under ASan).
TEST(FrameRecord, ADamagedOrForeignRecordIsRefusedWithItsName) {
  const Sample s = sample(20000);
  const fs::path p = written(s, "good.gpf");
  const std::string good = slurp(p);
  ASSERT_NO_THROW(read_frame_record(p));
  const fs::path bad = scratch("bad.gpf");
  auto refused = [&](const std::string& bytes, const std::string& what) {
    spill(bad, bytes);
    try {
      read_frame_record(bad);
      ADD_FAILURE() << what << ": read as a record";
    } catch (const FileIOError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    }
  };
  std::mt19937_64 rng(5);
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < 400; ++k) at.push_back(k);  // every header and length byte
  for (int k = 0; k < 300; ++k) at.push_back(rng() % good.size());
  for (std::size_t k = good.size() - 16; k < good.size(); ++k) at.push_back(k);  // the trailer
  for (std::size_t k : at) {
    std::string b = good;
    b[k] = static_cast<char>(b[k] ^ (1 + rng() % 255));
    refused(b, "byte " + std::to_string(k) + " changed");
  }
  for (std::size_t k = 0; k < 400; ++k) refused(good.substr(0, k), "cut at " + std::to_string(k));
  for (int k = 0; k < 50; ++k) {
    const std::size_t n = rng() % good.size();
    refused(good.substr(0, n), "cut at " + std::to_string(n));
  }
  refused(good + "x", "a byte appended");
  std::string v4 = good;
  v4[7] = '4';
  refused(v4, "version 4");
}

// A record that cannot be written (its folder gone) says which file.
TEST(FrameRecord, AnUnwritableRecordNamesItsFile) {
  const Sample s = sample(10);
  const fs::path p = scratch("gone") / "frame.gpf";
  try {
    write_frame_record(p, 0, s.info, s.ids, 0.0, s.views);
    FAIL() << "written into a folder that does not exist";
  } catch (const FileIOError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
}

// A resume reads every record of .partial, damaged ones too: refusing one must not leak its
// file descriptor (a run over thousands of frames would run out of them).
TEST(FrameRecord, RefusedRecordsLeaveNoFileOpen) {
  const fs::path p = scratch("short.gpf");
  spill(p, "GPFRAME5 short");
  auto open_fds = [] {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator("/proc/self/fd")) ++n;
    return n;
  };
  const std::size_t before = open_fds();
  for (int k = 0; k < 100; ++k) EXPECT_THROW(read_frame_record(p), FileIOError);
  EXPECT_EQ(open_fds(), before);
}
