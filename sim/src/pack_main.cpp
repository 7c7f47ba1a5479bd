// granpipe-pack: writes a relaxed 2D disk packing and its biaxial frames to H5MD.
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <filesystem>

#include "granpipe_io/h5md_writer.hpp"
#include "granpipe_sim/quasistatic_packer.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "granpipe-pack: a quasi-static 2D disk packing (compaction + biaxial frames) as H5MD"};
  granpipe::sim::PackerOptions o;
  std::string out;
  app.add_option("-o,--out", out, "Output H5MD file")->required();
  app.add_option("-n,--particles", o.particles, "Number of disks")->check(CLI::PositiveNumber);
  app.add_option("--seed", o.seed, "Random seed");
  app.add_option("--frames", o.shear_frames, "Biaxial frames after the compacted state")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--final-strain", o.final_strain, "eps22 at the last frame");
  app.add_option("--mean-stress", o.target_mean_stress,
                 "Target mean stress of the compaction, in kn");
  CLI11_PARSE(app, argc, argv);
  try {
    // Written under a temporary name and renamed: a killed run never leaves a half file.
    const std::string tmp = out + ".tmp";
    granpipe::sim::PackerReport rep;
    {
      granpipe::io::H5mdWriter w(tmp, 2, {"granpipe", "granpipe-pack", "", "lj"});
      rep = granpipe::sim::run_quasistatic_packer(o, [&](const granpipe::Frame& f) {
        w.append(f);
        spdlog::info("frame {}: {} particles, {} contacts", f.info.time, f.particles.rows(),
                     f.contacts->rows());
      });
    }
    std::filesystem::rename(tmp, out);
    spdlog::info(
        "wrote {}: {} frames, solid fraction {:.4f}, mean stress {:.3e} kn, n = {:.3f}, mean "
        "overlap {:.2e}, {} FIRE steps",
        out, rep.frames, rep.solid_fraction, rep.mean_stress, rep.coordination, rep.mean_overlap,
        rep.fire_steps);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
