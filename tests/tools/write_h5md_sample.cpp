// Writes a small 3D H5MD trajectory and, beside it, the expected positions as text, for the
// outside-reader test (h5md_crossread.py).
#include <cstdio>
#include <fstream>
#include <random>

#include "granpipe_io/h5md_writer.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: write_h5md_sample OUT.h5 EXPECTED.txt\n");
    return 2;
  }
  using namespace granpipe;
  io::H5mdWriter w(argv[1], 3);
  std::ofstream expected(argv[2]);
  expected.precision(17);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 20);
  const int n = 50, frames = 4;
  for (int t = 0; t < frames; ++t) {
    Frame f;
    f.info.dim = 3;
    f.info.step = 1000 * t;
    f.info.time = 0.1 * t;
    Eigen::Matrix3d h = Eigen::Matrix3d::Identity() * 20.0;
    h(0, 1) = 1.5;  // triclinic: MDAnalysis must turn the edge vectors into its box
    f.info.cell = Cell(3, h, Eigen::Vector3d::Zero(), {true, true, true});
    f.particles = Table(RowKind::kParticle, n, 3);
    auto id = f.particles.add_values<std::int64_t>("id");
    auto x = f.particles.add_values<double>("position", Shape::kVector);
    auto v = f.particles.add_values<double>("velocity", Shape::kVector);
    for (int k = 0; k < n; ++k) {
      id[k] = k;
      for (int q = 0; q < 3; ++q) {
        x[3 * k + q] = u(rng);
        v[3 * k + q] = 0.01 * q;
        expected << x[3 * k + q] << (q == 2 ? "\n" : " ");
      }
    }
    w.append(f);
  }
  return 0;
}
