#include "initial_packing.hpp"

#include "granpipe/error.hpp"
#include "granpipe_io/lammps_data.hpp"
#include "granpipe_io/open_source.hpp"

namespace granpipe {

namespace {

/// A LAMMPS data file by its name: "*.data", "*.lmp", "data.*" (LAMMPS's examples' habit).
bool looks_like_data_file(const std::filesystem::path& p) {
  const std::string ext = p.extension().string(), name = p.filename().string();
  return ext == ".data" || ext == ".lmp" || name.rfind("data.", 0) == 0;
}

}  // namespace

namespace {

Frame read_packing(const sim::dem::InitialState& initial, int dimension, bool dimension_given);

}  // namespace

Frame read_initial_packing(const sim::dem::InitialState& initial, int dimension,
                           bool dimension_given) {
  // A reader's error names the file, line or frame and field; the scene's place goes first,
  // so that the message says which scene asked for the file.
  try {
    return read_packing(initial, dimension, dimension_given);
  } catch (const FileIOError& e) {
    throw FileIOError(initial.where + ": initial.from: " + e.path(), e.reason(), e.line(),
                      e.frame());
  }
}

namespace {

Frame read_packing(const sim::dem::InitialState& initial, int dimension, bool dimension_given) {
  const std::string where = initial.where + ": initial.from: " + initial.from.string() + ": ";
  if (!std::filesystem::exists(initial.from)) throw InputError(where + "no such file");
  std::string format = initial.format;
  if (format == "auto" && looks_like_data_file(initial.from)) format = "lammps_data";
  if (format == "lammps_data") {
    if (initial.frame != 0 && initial.frame != -1)
      throw InputError(where + "a data file holds one frame (initial.frame " +
                       std::to_string(initial.frame) + ")");
    return io::read_lammps_data(initial.from, dimension);
  }
  std::unique_ptr<io::TrajectorySource> source;
  try {
    source = io::open_source(format, initial.from);
  } catch (const InputError& e) {
    throw InputError(where + e.what() + " (initial.format: h5md, lammps, liggghts or lammps_data)");
  }
  const std::int64_t n = source->info().frames;
  const std::int64_t k = initial.frame < 0 ? n + initial.frame : initial.frame;
  if (k < 0 || k >= n)
    throw InputError(where + "initial.frame " + std::to_string(initial.frame) +
                     ", but the file has " + std::to_string(n) + " frame(s) (0 .. " +
                     std::to_string(n - 1) + ", or -1 .. -" + std::to_string(n) + " from the end)");
  if (dimension_given && source->info().dim != dimension)
    throw InputError(where + "the file is " + std::to_string(source->info().dim) +
                     "D, particles.dimension says " + std::to_string(dimension));
  io::ColumnRequest request;
  request.all = false;
  request.particle_columns = {particle_col::kRadius, particle_col::kPosition,
                              particle_col::kVelocity, particle_col::kAngularVelocity};
  // Only the columns the file has: a dump without spins still gives a packing.
  std::set<std::string> have;
  for (const auto& c : source->info().particle_columns) have.insert(c.name);
  for (auto it = request.particle_columns.begin(); it != request.particle_columns.end();)
    it = have.count(*it) ? std::next(it) : request.particle_columns.erase(it);
  if (!have.count(particle_col::kRadius))
    throw InputError(where +
                     "the file has no radius (a LAMMPS dump needs a radius or diameter "
                     "column; it has: " +
                     [&] {
                       std::string list;
                       for (const auto& c : have) list += (list.empty() ? "" : ", ") + c;
                       return list;
                     }() +
                     ")");
  return source->read(k, request);
}

}  // namespace

}  // namespace granpipe
