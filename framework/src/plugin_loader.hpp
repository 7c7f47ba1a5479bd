// Finds, checks and loads plugin shared libraries; the only place that calls dlopen.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "granpipe/error.hpp"
#include "granpipe/measure.hpp"
#include "granpipe/plugin_abi.h"

namespace granpipe {

/// A refused plugin. Each cause has its own code so that tests and scripts can tell them apart.
class PluginLoadError : public Error {
 public:
  enum class Code {
    kNotFound = 1,      ///< a requested plugin id is in no library on the search path
    kOpenFailed,        ///< dlopen failed (missing dependency, not a shared object)
    kMissingSymbol,     ///< no granpipe_plugin_entry_v1
    kAbiMajorMismatch,  ///< built for another ABI major
    kAbiMinorNewer,     ///< built for a newer ABI minor than this host knows
    kStructTooLarge,    ///< a descriptor struct larger than this host knows
    kBuildTagMismatch,  ///< compiler ABI / standard library / widths / granpipe version differ
    kDuplicateId,       ///< two libraries provide the same measure id
    kInitFailed,        ///< the library's init refused
    kBadDescriptor,     ///< null or malformed descriptor
    kLayoutMismatch,    ///< SDK types of another size, alignment or member offsets
  };
  PluginLoadError(Code code, const std::string& message) : Error(message), code_(code) {}
  Code code() const { return code_; }

 private:
  Code code_;
};

const char* plugin_error_code_name(PluginLoadError::Code c);

/// One loaded library (kept open while any measure of it is in use).
struct PluginLibrary {
  std::filesystem::path path;
  void* handle = nullptr;
  const gp_plugin_descriptor* descriptor = nullptr;
  std::string log_prefix;
  ~PluginLibrary();
};

/// One measure a library provides, with its spec rebuilt from the C tables.
struct PluginMeasure {
  MeasureSpec spec;
  const gp_measure_entry* entry = nullptr;
  std::shared_ptr<PluginLibrary> library;
};

/// A library on the search path that was not loaded, and why.
struct PluginRefusal {
  std::filesystem::path file;
  PluginLoadError::Code code;
  std::string message;
};

/// The set of measures found on a search path.
class PluginRegistry {
 public:
  /// Loads every `granpipe_*.so` in each directory (non-recursive), in order. Missing
  /// directories are skipped. A refused library is recorded (refused()) and warned about, not
  /// thrown: it is fatal only to whoever needs an id no loaded library provides (get(),
  /// build_dag). A measure id a library earlier on the path provides already is shadowed
  /// (the earlier one is used), with a warning; a library left with nothing new is not loaded.
  void load_directories(const std::vector<std::filesystem::path>& dirs);
  /// Loads one library file. @throws PluginLoadError.
  void load_file(const std::filesystem::path& file);

  const PluginMeasure* find(const std::string& id) const;
  /// @throws what not_found() throws.
  const PluginMeasure& get(const std::string& id) const;
  /// Why `id` is in no loaded library: a PluginLoadError with the code of the first refused
  /// library (it may have held the id) naming every refusal, or kNotFound with the nearest
  /// id and the search path. `context` (a file:line:col, a node) starts the message.
  [[noreturn]] void not_found(const std::string& id, const std::string& context = "") const;
  std::vector<const PluginMeasure*> all() const;
  std::vector<std::filesystem::path> searched() const { return searched_; }
  const std::vector<PluginRefusal>& refused() const { return refused_; }

 private:
  std::map<std::string, PluginMeasure> measures_;
  std::vector<PluginRefusal> refused_;
  std::vector<std::filesystem::path> searched_;
  std::vector<std::filesystem::path> loaded_files_;
};

/// The default search path: the pipeline's plugin_path entries (relative to the pipeline
/// file), then $GRANPIPE_PLUGIN_PATH (':'-separated), then the build tree's plugins/ when
/// the executable runs from the build tree, else the installed plugin directory.
std::vector<std::filesystem::path> plugin_search_path(
    const std::vector<std::filesystem::path>& from_pipeline);

/// The closest string among candidates by edit distance (for "did you mean" hints).
std::string nearest_name(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace granpipe
