// granpipe::testing's LoadedMeasure (granpipe/testing.hpp): the host's own loader and
// instance handles behind a header that includes only the SDK.
#include "granpipe/testing.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>

#include "measure_instance.hpp"
#include "plugin_loader.hpp"

#ifndef GRANPIPE_TESTING_PLUGIN_DIRS
#define GRANPIPE_TESTING_PLUGIN_DIRS ""
#endif

namespace granpipe::testing {

namespace {
/// The installed plugin folder beside this library (LIBDIR/granpipe/plugins), found from where
/// the library itself was loaded; in a build tree it does not exist.
std::filesystem::path installed_plugin_dir() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void*>(&installed_plugin_dir), &info) || !info.dli_fname) return {};
  return std::filesystem::path(info.dli_fname).parent_path() / "granpipe" / "plugins";
}

/// Explicit folders, then $GRANPIPE_PLUGIN_PATH, then granpipe's own plugin folder: the
/// installed one beside this library, else the build tree's (a missing one is skipped).
std::vector<std::filesystem::path> search_path(const std::vector<std::string>& explicit_dirs) {
  std::vector<std::filesystem::path> dirs(explicit_dirs.begin(), explicit_dirs.end());
  auto split = [&](const std::string& s) {
    std::size_t at = 0;
    while (at <= s.size()) {
      std::size_t colon = s.find(':', at);
      if (colon == std::string::npos) colon = s.size();
      if (colon > at) dirs.emplace_back(s.substr(at, colon - at));
      at = colon + 1;
    }
  };
  if (const char* env = std::getenv("GRANPIPE_PLUGIN_PATH")) split(env);
  std::error_code ec;
  if (const auto installed = installed_plugin_dir();
      !installed.empty() && std::filesystem::is_directory(installed, ec))
    dirs.push_back(installed);
  else
    split(GRANPIPE_TESTING_PLUGIN_DIRS);
  return dirs;
}
}  // namespace

struct LoadedMeasure::Impl {
  PluginRegistry registry;
  const PluginMeasure* measure = nullptr;
  std::unique_ptr<MeasureInstance> instance;
  bool wants_mean_field = false;
};

LoadedMeasure::LoadedMeasure(const std::string& id, const ParamValues& overrides,
                             const std::vector<std::string>& plugin_dirs)
    : impl_(std::make_unique<Impl>()) {
  impl_->registry.load_directories(search_path(plugin_dirs));
  impl_->measure = &impl_->registry.get(id);
  ParamValues p;
  const auto& specs = impl_->measure->spec.params;
  for (const auto& s : specs) p.set(s.name, s.default_value);
  for (const auto& [k, v] : overrides.all()) {
    const auto it =
        std::find_if(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == k; });
    if (it == specs.end()) throw InputError("testing: '" + id + "' has no parameter '" + k + "'");
    if (const std::string why = check_param(*it, v); !why.empty())
      throw InputError("testing: '" + id + "' parameter '" + k + "' " + why);
    p.set(k, v);
  }
  impl_->instance = std::make_unique<MeasureInstance>(*impl_->measure, p);
  for (const auto& port : impl_->measure->spec.inputs)
    impl_->wants_mean_field |= port.name == kMeanFieldTable;
}

LoadedMeasure::~LoadedMeasure() = default;
LoadedMeasure::LoadedMeasure(LoadedMeasure&&) noexcept = default;
LoadedMeasure& LoadedMeasure::operator=(LoadedMeasure&&) noexcept = default;

const MeasureSpec& LoadedMeasure::spec() const {
  return impl_->measure->spec;
}

OutputTables LoadedMeasure::compute(const FrameInfo& f, const InputTables& in) {
  InputTables with = in;
  Table mean_field;
  if (impl_->wants_mean_field && !in.find(kMeanFieldTable)) {
    mean_field = mean_field_table(f);
    with.set(kMeanFieldTable, &mean_field);
  }
  OutputTables out;
  impl_->instance->compute(f, with, out);
  return out;
}

OutputTables LoadedMeasure::reduce(const std::vector<std::pair<FrameInfo, OutputTables>>& frames) {
  std::unique_ptr<ReductionHandle> total;
  for (const auto& [info, out] : frames) {
    auto r = impl_->instance->make_reduction();
    if (!r) return {};
    r->accumulate(info, out);
    if (!total)
      total = std::move(r);
    else
      total->merge(*r);
  }
  return total ? total->finish() : OutputTables();
}

}  // namespace granpipe::testing
