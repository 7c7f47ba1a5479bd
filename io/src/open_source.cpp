#include "granpipe_io/open_source.hpp"

#include "granpipe/error.hpp"
#include "granpipe_io/h5md_reader.hpp"

namespace granpipe::io {

std::unique_ptr<TrajectorySource> open_source(const std::string& format,
                                              const std::filesystem::path& path) {
  std::string f = format;
  if (f == "auto") {
    const std::string ext = path.extension().string();
    if (ext == ".h5" || ext == ".h5md" || ext == ".hdf5")
      f = "h5md";
    else
      throw InputError("source: cannot tell the format of " + path.string() +
                       " from its extension; name it (format: h5md)");
  }
  if (f == "h5md") return std::make_unique<H5mdReader>(path.string());
  throw InputError("source: unknown format '" + format + "' (known: h5md)");
}

}  // namespace granpipe::io
