// The plugin entry glue: turns C++ Measure classes into the C descriptor of plugin_abi.h.
//
// A plugin's plugin.cpp holds only:
//   #include <granpipe/plugin.hpp>
//   #include "my_measure.hpp"
//   GRANPIPE_PLUGIN("my_plugins", my::MyMeasure)      // one or more Measure classes
// Each class provides `static granpipe::MeasureSpec spec();` and a constructor taking
// `const granpipe::ParamValues&`.
#pragma once

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "granpipe/abi_layout.hpp"
#include "granpipe/large_buffer.hpp"
#include "granpipe/log.hpp"
#include "granpipe/measure.hpp"
#include "granpipe/plugin_abi.h"
#include "granpipe/version.hpp"

#if defined(_WIN32)
#define GRANPIPE_EXPORT __declspec(dllexport)
#else
#define GRANPIPE_EXPORT __attribute__((visibility("default")))
#endif

namespace granpipe {

/// The build tag of the code including this header (host and plugins compute it alike).
inline gp_build_tag current_build_tag() {
  gp_build_tag t{};
  t.struct_size = sizeof(gp_build_tag);
#if defined(_MSC_VER)
  std::snprintf(t.cxx_abi, sizeof t.cxx_abi, "msvc");
#else
  std::snprintf(t.cxx_abi, sizeof t.cxx_abi, "itanium");
#endif
#if defined(_LIBCPP_VERSION)
  std::snprintf(t.stdlib, sizeof t.stdlib, "libc++");
  t.cxx11_abi = -1;
#elif defined(__GLIBCXX__)
  std::snprintf(t.stdlib, sizeof t.stdlib, "libstdc++");
  t.cxx11_abi = _GLIBCXX_USE_CXX11_ABI;
#else
  std::snprintf(t.stdlib, sizeof t.stdlib, "other");
  t.cxx11_abi = -1;
#endif
  t.index_bits = static_cast<int32_t>(8 * sizeof(std::size_t));
  t.real_bits = static_cast<int32_t>(8 * sizeof(double));
  t.granpipe_major = GRANPIPE_VERSION_MAJOR;
  t.granpipe_minor = GRANPIPE_VERSION_MINOR;
  return t;
}

inline std::string build_tag_text(const gp_build_tag& t) {
  return std::string(t.cxx_abi) + "/" + t.stdlib + " cxx11abi=" + std::to_string(t.cxx11_abi) +
         " index=" + std::to_string(t.index_bits) + " real=" + std::to_string(t.real_bits) +
         " granpipe=" + std::to_string(t.granpipe_major) + "." + std::to_string(t.granpipe_minor);
}

namespace detail {

/// Runs f, turning any exception into a status. Nothing escapes across the C boundary.
template <class F>
int32_t guarded(gp_status* st, F&& f) {
  auto fail = [&](int32_t code, const char* what) {
    st->code = code;
    std::snprintf(st->message, sizeof st->message, "%s", what);
    return code;
  };
  try {
    st->code = GP_OK;
    st->message[0] = '\0';
    f();
    return GP_OK;
  } catch (const InputError& e) {
    return fail(GP_ERROR_INPUT, e.what());
  } catch (const InternalError& e) {
    return fail(GP_ERROR_INTERNAL, e.what());
  } catch (const std::exception& e) {
    return fail(GP_ERROR_COMPUTE, e.what());
  } catch (...) {
    return fail(GP_ERROR_INTERNAL, "unknown exception (not derived from std::exception)");
  }
}

template <class M>
struct Trampolines {
  static void* create(const void* params, gp_status* st) {
    M* m = nullptr;
    guarded(st, [&] { m = new M(*static_cast<const ParamValues*>(params)); });
    return m;
  }
  static void destroy(void* instance) { delete static_cast<M*>(instance); }
  static int32_t compute(void* instance, const void* frame, const void* inputs, void* outputs,
                         gp_status* st) {
    return guarded(st, [&] {
      static_cast<M*>(instance)->compute(*static_cast<const FrameInfo*>(frame),
                                         *static_cast<const InputTables*>(inputs),
                                         *static_cast<OutputTables*>(outputs));
    });
  }
  static void* create_reduction(void* instance, gp_status* st) {
    Reduction* r = nullptr;
    guarded(st, [&] { r = static_cast<M*>(instance)->make_reduction().release(); });
    return r;
  }
  static void destroy_reduction(void* r) { delete static_cast<Reduction*>(r); }
  static int32_t accumulate(void* r, const void* frame, const void* outputs, gp_status* st) {
    return guarded(st, [&] {
      static_cast<Reduction*>(r)->accumulate(*static_cast<const FrameInfo*>(frame),
                                             *static_cast<const OutputTables*>(outputs));
    });
  }
  static int32_t merge(void* r, const void* later, gp_status* st) {
    return guarded(
        st, [&] { static_cast<Reduction*>(r)->merge(*static_cast<const Reduction*>(later)); });
  }
  static int32_t finish(const void* r, void* out, gp_status* st) {
    return guarded(
        st, [&] { *static_cast<OutputTables*>(out) = static_cast<const Reduction*>(r)->finish(); });
  }
};

/// Owns the C tables built from one MeasureSpec; deque keeps element addresses stable.
struct SpecStorage {
  MeasureSpec spec;
  std::deque<std::string> strings;
  std::deque<std::vector<gp_column_info>> columns;
  std::deque<std::vector<const char*>> choices;
  std::vector<gp_param_info> params;
  std::vector<gp_port_info> inputs, outputs, summaries;

  const char* keep(const std::string& s) { return strings.emplace_back(s).c_str(); }

  std::vector<gp_port_info> ports(const std::vector<TableSpec>& specs) {
    std::vector<gp_port_info> out;
    for (const auto& t : specs) {
      auto& cols = columns.emplace_back();
      for (const auto& c : t.columns)
        cols.push_back({keep(c.name), static_cast<int32_t>(c.dtype), static_cast<int32_t>(c.shape),
                        (c.required ? 1 : 0) | (c.finite ? 2 : 0), keep(c.unit), keep(c.doc)});
      out.push_back({keep(t.name), static_cast<int32_t>(t.row_kind),
                     static_cast<uint32_t>(cols.size()), cols.data(), keep(t.doc),
                     t.optional ? 1 : 0});
    }
    return out;
  }

  explicit SpecStorage(MeasureSpec s) : spec(std::move(s)) {
    for (const auto& p : spec.params) {
      auto& ch = choices.emplace_back();
      for (const auto& c : p.choices) ch.push_back(keep(c));
      params.push_back({keep(p.name), static_cast<int32_t>(p.type),
                        keep(param_value_text(p.default_value)), keep(p.unit), p.min ? 1 : 0,
                        p.max ? 1 : 0, p.min.value_or(0.0), p.max.value_or(0.0),
                        static_cast<uint32_t>(ch.size()), ch.data(), keep(p.doc)});
    }
    inputs = ports(spec.inputs);
    outputs = ports(spec.outputs);
    summaries = ports(spec.summary_outputs);
  }
};

template <class M>
gp_measure_entry make_entry(std::deque<SpecStorage>& store) {
  SpecStorage& s = store.emplace_back(M::spec());
  gp_measure_entry e{};
  e.struct_size = sizeof(gp_measure_entry);
  e.id = s.keep(s.spec.id);
  e.version = s.keep(s.spec.version);
  e.author = s.keep(s.spec.author);
  e.summary = s.keep(s.spec.summary);
  e.doc = s.keep(s.spec.doc);
  e.param_count = static_cast<uint32_t>(s.params.size());
  e.params = s.params.data();
  e.input_count = static_cast<uint32_t>(s.inputs.size());
  e.inputs = s.inputs.data();
  e.output_count = static_cast<uint32_t>(s.outputs.size());
  e.outputs = s.outputs.data();
  e.summary_count = static_cast<uint32_t>(s.summaries.size());
  e.summary_outputs = s.summaries.data();
  e.create = &Trampolines<M>::create;
  e.destroy = &Trampolines<M>::destroy;
  e.compute = &Trampolines<M>::compute;
  e.create_reduction = &Trampolines<M>::create_reduction;
  e.destroy_reduction = &Trampolines<M>::destroy_reduction;
  e.accumulate = &Trampolines<M>::accumulate;
  e.merge = &Trampolines<M>::merge;
  e.finish = &Trampolines<M>::finish;
  std::vector<LabelSpec> labels;
  for (const auto& t : s.spec.outputs)
    for (const auto& c : t.columns)
      if (!c.labels.empty()) labels.push_back({t.name, c.name, c.labels});
  e.figures = s.keep(figure_text(s.spec.figures, s.spec.polygons, labels));
  return e;
}

inline int32_t default_init(const gp_host_api* host, gp_status* st) {
  st->code = GP_OK;
  st->message[0] = '\0';
  // Each field only where the host's struct reaches it: an older host's is shorter.
  const auto has = [&](std::size_t offset, std::size_t size) {
    return host && host->struct_size >= offset + size;
  };
  if (has(offsetof(gp_host_api, log), sizeof host->log))
    set_log_callback(reinterpret_cast<LogCallback>(host->log), host->ctx);
  if (has(offsetof(gp_host_api, buffer_give), sizeof host->buffer_give) && host->buffer_take &&
      host->buffer_give)
    large_buffer::use_host(host->buffer_take, host->buffer_give);
  return GP_OK;
}

/// The descriptor of a library holding measures Ms..., built once (static storage).
struct DescriptorHolder {
  std::deque<SpecStorage> specs;
  std::vector<gp_measure_entry> entries;
  std::string name;
  std::string layout = abi_layout_text();
  gp_plugin_descriptor descriptor{};
};

template <class... Ms>
DescriptorHolder* make_descriptor(const char* library_name) {
  auto* h = new DescriptorHolder();  // lives as long as the library; never freed on purpose
  (h->entries.push_back(make_entry<Ms>(h->specs)), ...);
  h->name = library_name;
  auto& d = h->descriptor;
  d.struct_size = sizeof(gp_plugin_descriptor);
  d.abi_major = GP_ABI_MAJOR;
  d.abi_minor = GP_ABI_MINOR;
  d.build_tag = current_build_tag();
  d.library_name = h->name.c_str();
  d.measure_count = static_cast<uint32_t>(h->entries.size());
  d.measures = h->entries.data();
  d.init = &default_init;
  d.layout = h->layout.c_str();
  return h;
}

}  // namespace detail
}  // namespace granpipe

/// Defines the plugin's one exported entry symbol for the Measure classes listed.
#define GRANPIPE_PLUGIN(LIBRARY_NAME, ...)                                                \
  extern "C" GRANPIPE_EXPORT const gp_plugin_descriptor* granpipe_plugin_entry_v1(void) { \
    static const ::granpipe::detail::DescriptorHolder* holder =                           \
        ::granpipe::detail::make_descriptor<__VA_ARGS__>(LIBRARY_NAME);                   \
    return &holder->descriptor;                                                           \
  }
