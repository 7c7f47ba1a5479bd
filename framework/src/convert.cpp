#include "convert.hpp"

#include <spdlog/spdlog.h>

#include <set>

#include "granpipe/error.hpp"
#include "granpipe_io/h5md_writer.hpp"
#include "granpipe_io/lammps_writer.hpp"
#include "granpipe_io/open_source.hpp"
#include "pad_to_3d.hpp"
#include "pipeline_file.hpp"
#include "progress.hpp"
#include "rescale_units.hpp"
#include "source_factory.hpp"

namespace fs = std::filesystem;

namespace granpipe {

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

enum class OutFormat { kH5md, kLammps };

OutFormat out_format(const fs::path& out) {
  const std::string s = out.string();
  for (const char* e : {".h5", ".h5md", ".hdf5"})
    if (ends_with(s, e)) return OutFormat::kH5md;
  for (const char* e : {".dump", ".lammpstrj"})
    if (ends_with(s, e)) return OutFormat::kLammps;
  throw InputError("convert: cannot tell the output format of '" + s +
                   "' (use .h5 or .h5md for H5MD, .dump or .lammpstrj for a LAMMPS dump)");
}

/// OUT's contact dump: run.dump -> run.contacts.dump.
fs::path default_contacts(const fs::path& out) {
  fs::path p = out;
  return p.replace_extension(".contacts" + out.extension().string());
}

/// Removes the temporary outputs unless released (a failed conversion leaves nothing).
struct Partial {
  std::vector<fs::path> paths;
  bool keep = false;
  ~Partial() {
    if (keep) return;
    std::error_code ec;
    for (const auto& p : paths) fs::remove(p, ec);
  }
};

/// The style IN's numbers are in: what it says, or what --units declares where it says
/// nothing or says lj. nullptr: unknown.
const io::UnitStyle* input_units(const io::SourceInfo& info, const ConvertOptions& o) {
  const io::UnitStyle* said = info.units.empty() ? nullptr : io::find_unit_style(info.units);
  if (o.units.empty()) return said;
  const io::UnitStyle& declared = io::unit_style(o.units, "convert --units");
  if (said && !said->reduced && said != &declared)
    throw InputError("convert --units " + o.units + ": " + info.path + " says its numbers are in " +
                     std::string(said->name) +
                     " units; --units declares the style of an input that does not say (a "
                     "LAMMPS dump) or is reduced (lj). Use --to-units to rescale");
  if (said && said->reduced && !declared.reduced)
    spdlog::info("{}: reduced (lj) numbers declared as {} units", info.path, o.units);
  return &declared;
}

/// The style to rescale into, checked against the input's.
const io::UnitStyle* output_rescale(const io::UnitStyle* from, const io::SourceInfo& info,
                                    const ConvertOptions& o) {
  if (o.to_units.empty()) return nullptr;
  const io::UnitStyle& to = io::unit_style(o.to_units, "convert --to-units");
  if (to.reduced)
    throw InputError("convert --to-units lj: reduced units have no scale to rescale into");
  if (!from)
    throw InputError("convert --to-units " + o.to_units + ": " + info.path +
                     " does not say its unit style: declare it with --units STYLE (one of " +
                     io::unit_style_names() + ")");
  if (from->reduced)
    throw InputError("convert --to-units " + o.to_units + ": " + info.path +
                     " is in reduced units (lj): declare what they stand for with --units STYLE");
  return &to;
}

}  // namespace

ConvertReport convert(const ConvertOptions& o) {
  const OutFormat of = out_format(o.out);
  std::unique_ptr<io::TrajectorySource> src;
  std::int64_t start = 0, stop = -1, step = 1;
  const std::string in = o.in.string();
  if (ends_with(in, ".yaml") || ends_with(in, ".yml")) {
    const PipelineSpec spec = parse_pipeline_file(o.in, /*source_only=*/true);
    src = open_pipeline_source(spec);
    start = spec.source.start;
    stop = spec.source.stop.value_or(-1);
    step = spec.source.step;
  } else {
    src = io::open_source(o.format, o.in);
  }
  const io::SourceInfo& info = src->info();
  if (stop < 0 || stop > info.frames) stop = info.frames;
  const bool contacts = o.contacts && info.has_contacts;
  if (contacts && info.contacts_from_geometry)
    spdlog::info("{}: no contact dump: the contacts written are detected from geometry", in);

  // An output that is an input (by file identity: a link or another spelling of the name
  // counts) would be replaced by its own conversion.
  std::vector<fs::path> outs{o.out};
  if (of == OutFormat::kLammps && contacts)
    outs.push_back(o.contacts_out.empty() ? default_contacts(o.out) : o.contacts_out);
  for (const std::string& input : info.inputs)
    for (const fs::path& out : outs) {
      std::error_code ec;
      if (fs::exists(out, ec) && fs::equivalent(input, out, ec))
        throw InputError("convert: the output " + out.string() + " is the input " + input +
                         ": choose another output name");
    }

  ConvertReport report;
  Partial partial;
  const fs::path tmp_out = o.out.string() + ".partial";
  partial.paths.push_back(tmp_out);
  fs::path contacts_out, tmp_contacts;
  if (of == OutFormat::kLammps && contacts) {
    contacts_out = o.contacts_out.empty() ? default_contacts(o.out) : o.contacts_out;
    tmp_contacts = contacts_out.string() + ".partial";
    partial.paths.push_back(tmp_contacts);
  }
  std::unique_ptr<io::H5mdWriter> h5;
  std::unique_ptr<io::LammpsDumpWriter> dump;
  const bool pad = o.as_3d > 0 && info.dim == 2;
  if (o.as_3d > 0 && info.dim == 3) spdlog::info("{}: already 3D; --as-3d changes nothing", in);
  const io::UnitStyle* from = input_units(info, o);
  const io::UnitStyle* rescale = output_rescale(from, info, o);
  const io::UnitStyle* out_units = rescale ? rescale : from;
  std::set<std::string> unscaled;  // float columns of unknown dimension, left as they are
  if (of == OutFormat::kH5md) {
    io::H5mdWriterOptions wo;
    if (out_units) wo.units = std::string(out_units->name);
    h5 = std::make_unique<io::H5mdWriter>(tmp_out.string(), pad ? 3 : info.dim, wo);
  } else {
    if (out_units)
      spdlog::info("{}: a LAMMPS dump does not record units: its numbers are in {} units",
                   o.out.string(), out_units->name);
    dump = std::make_unique<io::LammpsDumpWriter>(tmp_out.string(), tmp_contacts.string());
  }
  io::ColumnRequest req;  // every column
  req.all = true;
  Progress progress("convert", (stop - start + step - 1) / step, o.progress);
  for (std::int64_t k = start; k < stop; k += step) {
    Frame f = src->read(k, req);
    if (!contacts) f.contacts.reset();
    if (pad) f = pad_to_3d(f, o.as_3d);  // the thickness in IN's units, rescaled with the rest
    if (rescale) f = rescale_units(f, *from, *rescale, unscaled);
    try {
      if (h5)
        h5->append(f);
      else
        dump->append(f);
    } catch (const FileIOError&) {
      throw;
    } catch (const Error& e) {
      throw InputError(in + ": frame " + std::to_string(k) + " (step " +
                       std::to_string(f.info.step) + "): " + e.what());
    }
    ++report.frames;
    progress.update(report.frames);
  }
  progress.finish();
  if (!unscaled.empty()) {
    std::string names;
    for (const auto& c : unscaled) names += (names.empty() ? "" : ", ") + c;
    spdlog::warn("{}: columns of unknown dimension kept as they are (no unit written): {}", in,
                 names);
  }
  if (h5) {
    h5->flush();
    h5.reset();
  } else {
    dump->close();
  }
  fs::rename(tmp_out, o.out);
  if (!tmp_contacts.empty()) {
    fs::rename(tmp_contacts, contacts_out);
    report.contacts_out = contacts_out;
  }
  partial.keep = true;
  return report;
}

}  // namespace granpipe
