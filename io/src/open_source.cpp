#include "granpipe_io/open_source.hpp"

#include "granpipe/error.hpp"
#include "granpipe_io/h5md_reader.hpp"
#include "granpipe_io/lammps_source.hpp"

namespace granpipe::io {

std::unique_ptr<TrajectorySource> open_source(const std::string& format,
                                              const std::filesystem::path& path) {
  std::string f = format;
  if (f == "auto") {
    const std::string ext = path.extension().string();
    const std::string name = path.filename().string();
    if (ext == ".h5" || ext == ".h5md" || ext == ".hdf5")
      f = "h5md";
    else if (ext == ".dump" || ext == ".lammpstrj" || name.find(".dump") != std::string::npos ||
             name.find(".lammpstrj") != std::string::npos)
      f = "lammps";
    else
      throw InputError("source: cannot tell the format of " + path.string() +
                       " from its extension; name it (h5md, lammps or liggghts)");
  }
  if (f == "h5md") return std::make_unique<H5mdReader>(path.string());
  if (f == "lammps" || f == "liggghts") {
    LammpsSourceOptions o;  // an atom dump alone, with the defaults (inspect)
    o.format = f;
    o.atoms = {path.string()};
    return open_lammps(o);
  }
  throw InputError("source: unknown format '" + format + "' (known: h5md, lammps, liggghts)");
}

}  // namespace granpipe::io
