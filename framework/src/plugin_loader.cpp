#include "plugin_loader.hpp"

#include <dlfcn.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>

#include "granpipe/large_buffer.hpp"
#include "granpipe/plugin.hpp"
#include "granpipe/version.hpp"

#ifndef GRANPIPE_INSTALL_PLUGIN_DIR
#define GRANPIPE_INSTALL_PLUGIN_DIR "lib/granpipe/plugins"
#endif

namespace fs = std::filesystem;

namespace granpipe {

const char* plugin_error_code_name(PluginLoadError::Code c) {
  switch (c) {
    case PluginLoadError::Code::kNotFound:
      return "not-found";
    case PluginLoadError::Code::kOpenFailed:
      return "open-failed";
    case PluginLoadError::Code::kMissingSymbol:
      return "missing-symbol";
    case PluginLoadError::Code::kAbiMajorMismatch:
      return "abi-major-mismatch";
    case PluginLoadError::Code::kAbiMinorNewer:
      return "abi-minor-newer";
    case PluginLoadError::Code::kStructTooLarge:
      return "struct-too-large";
    case PluginLoadError::Code::kBuildTagMismatch:
      return "build-tag-mismatch";
    case PluginLoadError::Code::kDuplicateId:
      return "duplicate-id";
    case PluginLoadError::Code::kInitFailed:
      return "init-failed";
    case PluginLoadError::Code::kBadDescriptor:
      return "bad-descriptor";
    case PluginLoadError::Code::kLayoutMismatch:
      return "layout-mismatch";
  }
  return "?";
}

PluginLibrary::~PluginLibrary() {
  // Deliberately not dlclose'd: plugin code may still own objects (thread-locals, atexit
  // handlers) that the host destroys late; closing here would unmap code still referenced.
}

namespace {

constexpr const char* kFix =
    "fix: rebuild the plugin against this granpipe's SDK "
    "(find_package(granpipe) " GRANPIPE_VERSION_STRING
    ") with the same compiler and standard library";

[[noreturn]] void refuse(PluginLoadError::Code code, const fs::path& file, const std::string& what,
                         bool with_fix = true) {
  throw PluginLoadError(code, "plugin loader: " + file.string() + ": " + what + " [" +
                                  plugin_error_code_name(code) + "]" +
                                  (with_fix ? std::string("; ") + kFix : ""));
}

void host_log(void* ctx, int32_t level, const char* message) {
  const auto* prefix = static_cast<const std::string*>(ctx);
  const auto lvl = level <= 0   ? spdlog::level::debug
                   : level == 1 ? spdlog::level::info
                   : level == 2 ? spdlog::level::warn
                                : spdlog::level::err;
  spdlog::log(lvl, "[{}] {}", prefix ? *prefix : "plugin", message ? message : "");
}

// The host's large buffers for every plugin (large_buffer.hpp: one cache for the process).
void* host_buffer_take(std::uint64_t bytes) {
  try {
    return large_buffer::allocate(static_cast<std::size_t>(bytes));
  } catch (...) {
    return nullptr;  // nothing crosses the C boundary; the plugin's side throws bad_alloc
  }
}

void host_buffer_give(void* block, std::uint64_t bytes) {
  large_buffer::deallocate(block, static_cast<std::size_t>(bytes));
}

MeasureSpec spec_from_entry(const gp_measure_entry& e) {
  auto str = [](const char* s) { return std::string(s ? s : ""); };
  MeasureSpec s;
  s.id = str(e.id);
  s.version = str(e.version);
  s.author = str(e.author);
  s.summary = str(e.summary);
  s.doc = str(e.doc);
  for (uint32_t k = 0; k < e.param_count; ++k) {
    const gp_param_info& p = e.params[k];
    ParamSpec ps;
    ps.name = str(p.name);
    ps.type = static_cast<ParamType>(p.type);
    ps.unit = str(p.unit);
    ps.doc = str(p.doc);
    if (p.has_min) ps.min = p.min;
    if (p.has_max) ps.max = p.max;
    for (uint32_t c = 0; c < p.choice_count; ++c) ps.choices.push_back(str(p.choices[c]));
    const std::string def = str(p.default_value);
    switch (ps.type) {
      case ParamType::kBool:
        ps.default_value = def == "true";
        break;
      case ParamType::kInt:
        ps.default_value = static_cast<std::int64_t>(std::strtoll(def.c_str(), nullptr, 10));
        break;
      case ParamType::kFloat:
        ps.default_value = std::strtod(def.c_str(), nullptr);
        break;
      case ParamType::kString:
        ps.default_value = def;
        break;
    }
    s.params.push_back(ps);
  }
  auto ports = [&](uint32_t n, const gp_port_info* p) {
    std::vector<TableSpec> out;
    for (uint32_t k = 0; k < n; ++k) {
      TableSpec t;
      t.name = str(p[k].name);
      t.row_kind = static_cast<RowKind>(p[k].row_kind);
      t.doc = str(p[k].doc);
      t.optional = p[k].optional != 0;
      for (uint32_t c = 0; c < p[k].column_count; ++c) {
        const gp_column_info& ci = p[k].columns[c];
        t.columns.push_back({str(ci.name), static_cast<DType>(ci.dtype),
                             static_cast<Shape>(ci.shape), str(ci.unit), str(ci.doc),
                             (ci.flags & 1) != 0, (ci.flags & 2) != 0});
      }
      out.push_back(t);
    }
    return out;
  };
  s.inputs = ports(e.input_count, e.inputs);
  s.outputs = ports(e.output_count, e.outputs);
  s.summary_outputs = ports(e.summary_count, e.summary_outputs);
  // Minor 3 appended `figures`; an entry of a minor-2 plugin ends before it.
  if (e.struct_size >= offsetof(gp_measure_entry, figures) + sizeof(e.figures) && e.figures) {
    std::vector<LabelSpec> labels;
    parse_figure_text(e.figures, s.figures, s.polygons, &labels);
    for (const auto& l : labels) {
      ColumnSpec* c = nullptr;
      for (auto& t : s.outputs)
        if (t.name == l.table)
          for (auto& col : t.columns)
            if (col.name == l.column) c = &col;
      if (!c)
        throw InputError("labels for " + l.table + "." + l.column +
                         ", which is not one of the measure's output columns");
      c->labels = l.labels;
    }
  }
  return s;
}

bool same_tag(const gp_build_tag& a, const gp_build_tag& b) {
  return a.struct_size == b.struct_size &&
         std::strncmp(a.cxx_abi, b.cxx_abi, sizeof a.cxx_abi) == 0 &&
         std::strncmp(a.stdlib, b.stdlib, sizeof a.stdlib) == 0 && a.cxx11_abi == b.cxx11_abi &&
         a.index_bits == b.index_bits && a.real_bits == b.real_bits &&
         a.granpipe_major == b.granpipe_major &&
         // Below 1.0 a minor release may change anything (semantic versioning's 0.y).
         (a.granpipe_major > 0 || a.granpipe_minor == b.granpipe_minor);
}

}  // namespace

void PluginRegistry::load_file(const fs::path& file) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(file, ec);
  if (std::find(loaded_files_.begin(), loaded_files_.end(), canon) != loaded_files_.end()) return;
  if (!fs::exists(file)) refuse(PluginLoadError::Code::kOpenFailed, file, "no such file", false);

  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* err = dlerror();
    refuse(PluginLoadError::Code::kOpenFailed, file,
           std::string("cannot load shared library: ") + (err ? err : "?"), false);
  }
  auto entry = reinterpret_cast<gp_entry_fn>(dlsym(handle, GP_ENTRY_SYMBOL));
  if (!entry) {
    for (int major = 0; major < 10; ++major) {
      const std::string sym = "granpipe_plugin_entry_v" + std::to_string(major);
      if (major != GP_ABI_MAJOR && dlsym(handle, sym.c_str()))
        refuse(PluginLoadError::Code::kAbiMajorMismatch, file,
               "plugin exports " + sym + " (ABI major " + std::to_string(major) + "), host needs " +
                   GP_ENTRY_SYMBOL + " (ABI major " + std::to_string(GP_ABI_MAJOR) + ")");
    }
    refuse(PluginLoadError::Code::kMissingSymbol, file,
           std::string("no exported symbol ") + GP_ENTRY_SYMBOL +
               " (not a granpipe plugin, or built without GRANPIPE_PLUGIN(...))");
  }
  const gp_plugin_descriptor* d = entry();
  if (!d) refuse(PluginLoadError::Code::kBadDescriptor, file, "entry returned a null descriptor");
  if (d->struct_size > sizeof(gp_plugin_descriptor))
    refuse(PluginLoadError::Code::kStructTooLarge, file,
           "descriptor is " + std::to_string(d->struct_size) + " bytes, host knows " +
               std::to_string(sizeof(gp_plugin_descriptor)) +
               " (plugin built for a newer granpipe)");
  if (d->struct_size < sizeof(gp_plugin_descriptor))
    refuse(PluginLoadError::Code::kBadDescriptor, file,
           "descriptor is " + std::to_string(d->struct_size) + " bytes, expected " +
               std::to_string(sizeof(gp_plugin_descriptor)));
  const std::string pv = std::to_string(d->abi_major) + "." + std::to_string(d->abi_minor);
  const std::string hv = std::to_string(GP_ABI_MAJOR) + "." + std::to_string(GP_ABI_MINOR);
  if (d->abi_major != GP_ABI_MAJOR)
    refuse(PluginLoadError::Code::kAbiMajorMismatch, file, "plugin ABI " + pv + ", host ABI " + hv);
  if (d->abi_minor > GP_ABI_MINOR)
    refuse(PluginLoadError::Code::kAbiMinorNewer, file,
           "plugin ABI " + pv + " is newer than host ABI " + hv +
               " (upgrade granpipe, or rebuild the plugin against this SDK)");
  const gp_build_tag host_tag = current_build_tag();
  if (!same_tag(d->build_tag, host_tag))
    refuse(PluginLoadError::Code::kBuildTagMismatch, file,
           "plugin build tag '" + build_tag_text(d->build_tag) + "', host build tag '" +
               build_tag_text(host_tag) + "'");
  static const std::string host_layout = abi_layout_text();
  if (!d->layout)
    refuse(PluginLoadError::Code::kBadDescriptor, file, "descriptor has no layout text");
  if (const std::string diff = abi_layout_difference(d->layout, host_layout); !diff.empty())
    refuse(PluginLoadError::Code::kLayoutMismatch, file,
           "the SDK types it was compiled with differ from the host's (size/alignment @member "
           "offsets): " +
               diff + " (other SDK headers, or flags that change Eigen's alignment)");
  if (d->measure_count > 0 && !d->measures)
    refuse(PluginLoadError::Code::kBadDescriptor, file, "measure table is null");

  auto lib = std::make_shared<PluginLibrary>();
  lib->path = file;
  lib->handle = handle;
  lib->descriptor = d;
  lib->log_prefix = d->library_name ? d->library_name : file.stem().string();

  std::vector<PluginMeasure> found;
  for (uint32_t k = 0; k < d->measure_count; ++k) {
    const gp_measure_entry& e = d->measures[k];
    if (e.struct_size > sizeof(gp_measure_entry))
      refuse(PluginLoadError::Code::kStructTooLarge, file,
             "measure entry is " + std::to_string(e.struct_size) + " bytes, host knows " +
                 std::to_string(sizeof(gp_measure_entry)));
    if (e.struct_size < offsetof(gp_measure_entry, figures) || !e.id || !e.create || !e.destroy ||
        !e.compute)
      refuse(PluginLoadError::Code::kBadDescriptor, file,
             "measure entry " + std::to_string(k) + " is incomplete");
    PluginMeasure pm;
    try {
      pm = {spec_from_entry(e), &e, lib};
    } catch (const InputError& err) {
      refuse(PluginLoadError::Code::kBadDescriptor, file,
             "measure '" + std::string(e.id) + "': " + err.what());
    }
    if (const auto problems = figure_problems(pm.spec); !problems.empty())
      refuse(PluginLoadError::Code::kBadDescriptor, file,
             "measure '" + pm.spec.id +
                 "' declares a figure the report cannot draw: " + problems.front() +
                 (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)"
                                      : ""));
    // A row kind this host does not know would be written under a name it cannot give.
    for (const auto* ports : {&pm.spec.inputs, &pm.spec.outputs, &pm.spec.summary_outputs})
      for (const auto& t : *ports)
        if (static_cast<int>(t.row_kind) < 0 || static_cast<int>(t.row_kind) > kLastRowKind)
          refuse(PluginLoadError::Code::kBadDescriptor, file,
                 "measure '" + pm.spec.id + "' port '" + t.name + "' declares row kind " +
                     std::to_string(static_cast<int>(t.row_kind)) + "; this host knows 0-" +
                     std::to_string(kLastRowKind));
    if (auto it = measures_.find(pm.spec.id); it != measures_.end()) {
      // One plugin both in a build tree and installed: the search path's order decides.
      spdlog::warn(
          "plugin loader: measure '{}' {} of {} is shadowed by {} of {}, earlier on "
          "the plugin path [{}]",
          pm.spec.id, pm.spec.version, file.string(), it->second.spec.version,
          it->second.library->path.string(),
          plugin_error_code_name(PluginLoadError::Code::kDuplicateId));
      continue;
    }
    for (const auto& other : found)
      if (other.spec.id == pm.spec.id)
        refuse(PluginLoadError::Code::kDuplicateId, file,
               "measure id '" + pm.spec.id + "' appears twice in this library", false);
    found.push_back(std::move(pm));
  }
  if (found.empty() && d->measure_count > 0) {  // everything in it is shadowed
    loaded_files_.push_back(canon);
    return;
  }
  gp_host_api host{sizeof(gp_host_api), &lib->log_prefix, &host_log, &host_buffer_take,
                   &host_buffer_give};
  gp_status st{};
  if (d->init && d->init(&host, &st) != 0)
    refuse(PluginLoadError::Code::kInitFailed, file,
           std::string("plugin init failed: ") + st.message, false);
  for (auto& pm : found) {
    spdlog::debug("loaded measure '{}' {} from {}", pm.spec.id, pm.spec.version, file.string());
    measures_.emplace(pm.spec.id, std::move(pm));
  }
  loaded_files_.push_back(canon);
}

void PluginRegistry::load_directories(const std::vector<fs::path>& dirs) {
  std::vector<fs::path> seen;
  for (const auto& dir : dirs) {
    std::error_code ec;
    const fs::path canon = fs::weakly_canonical(dir, ec);
    if (std::find(seen.begin(), seen.end(), canon) != seen.end()) continue;
    seen.push_back(canon);
    searched_.push_back(dir);
    if (!fs::is_directory(dir, ec)) {
      spdlog::debug("plugin directory {} does not exist; skipped", dir.string());
      continue;
    }
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir, ec))
      // Plugins are named granpipe_NAME.so (granpipe_add_plugin): a helper library beside
      // them is not one, and is left alone rather than refused.
      if (e.is_regular_file() && e.path().extension() == ".so" &&
          e.path().filename().string().rfind("granpipe_", 0) == 0)
        files.push_back(e.path());
    std::sort(files.begin(), files.end());  // deterministic order => deterministic shadowing
    for (const auto& f : files) {
      try {
        load_file(f);
      } catch (const PluginLoadError& e) {
        spdlog::warn("{}", e.what());
        refused_.push_back({f, e.code(), e.what()});
      }
    }
  }
}

const PluginMeasure* PluginRegistry::find(const std::string& id) const {
  auto it = measures_.find(id);
  return it == measures_.end() ? nullptr : &it->second;
}

const PluginMeasure& PluginRegistry::get(const std::string& id) const {
  if (auto* m = find(id)) return *m;
  not_found(id);
}

void PluginRegistry::not_found(const std::string& id, const std::string& context) const {
  if (!refused_.empty()) {
    std::string list;
    for (const auto& r : refused_) list += "\n  " + r.message;
    throw PluginLoadError(refused_.front().code,
                          context + "plugin loader: no loaded library provides '" + id + "', and " +
                              std::to_string(refused_.size()) +
                              (refused_.size() == 1 ? " library on the plugin path was"
                                                    : " libraries on the plugin path were") +
                              " refused (it may be in one):" + list);
  }
  std::vector<std::string> ids;
  for (const auto& [k, v] : measures_) ids.push_back(k);
  std::string where;
  for (const auto& d : searched_) where += (where.empty() ? "" : ", ") + d.string();
  const std::string near = nearest_name(id, ids);
  throw PluginLoadError(PluginLoadError::Code::kNotFound,
                        context + "plugin loader: no plugin '" + id + "'" +
                            (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                            "; searched: " + (where.empty() ? "nothing" : where));
}

std::vector<const PluginMeasure*> PluginRegistry::all() const {
  std::vector<const PluginMeasure*> v;
  for (const auto& [k, m] : measures_) v.push_back(&m);
  return v;
}

std::vector<fs::path> plugin_search_path(const std::vector<fs::path>& from_pipeline) {
  std::vector<fs::path> dirs = from_pipeline;
  if (const char* env = std::getenv("GRANPIPE_PLUGIN_PATH")) {
    std::string s = env;
    size_t start = 0;
    while (start <= s.size()) {
      size_t colon = s.find(':', start);
      if (colon == std::string::npos) colon = s.size();
      if (colon > start) dirs.emplace_back(s.substr(start, colon - start));
      start = colon + 1;
    }
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path build_tree = exe.parent_path() / "plugins";
    if (fs::exists(exe.parent_path() / "CMakeCache.txt", ec) ||
        fs::exists(exe.parent_path().parent_path() / "CMakeCache.txt", ec))
      dirs.push_back(build_tree);
    else
      dirs.push_back(exe.parent_path().parent_path() / GRANPIPE_INSTALL_PLUGIN_DIR);
  }
  return dirs;
}

std::string nearest_name(const std::string& name, const std::vector<std::string>& candidates) {
  std::string best;
  size_t best_d = std::string::npos;
  for (const auto& c : candidates) {
    std::vector<size_t> prev(c.size() + 1), cur(c.size() + 1);
    for (size_t j = 0; j <= c.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= name.size(); ++i) {
      cur[0] = i;
      for (size_t j = 1; j <= c.size(); ++j)
        cur[j] = std::min(
            {prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (name[i - 1] == c[j - 1] ? 0 : 1)});
      std::swap(prev, cur);
    }
    if (prev[c.size()] < best_d) {
      best_d = prev[c.size()];
      best = c;
    }
  }
  // Only suggest when the name is plausibly a typo of it.
  return best_d != std::string::npos && best_d <= std::max<size_t>(2, name.size() / 3) ? best : "";
}

}  // namespace granpipe
