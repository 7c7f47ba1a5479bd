/* The plugin ABI: plain C, so that a host can inspect a plugin before trusting it.
 *
 * A plugin shared library exports exactly one symbol, GP_ENTRY_SYMBOL (the ABI major is in
 * its name), returning a descriptor. The descriptor and everything it points to is static:
 * listing and validating need no instance. Instance calls go through C function pointers
 * and never let an exception out; their payloads (FrameInfo, InputTables, OutputTables,
 * ParamValues) are the SDK's header-only C++ types. Two things pin their layout: the build
 * tag (the host refuses a plugin whose compiler ABI, standard library, index/real widths or
 * granpipe major differ from its own, and below granpipe 1.0 its minor too), and the layout
 * text (granpipe/abi_layout.hpp: size, alignment and member offsets of each of those types,
 * which must equal the host's).
 *
 * Compatibility rules: structs start with struct_size and only grow at the end; a minor
 * version bump only appends; the host refuses a newer minor and any struct larger than the
 * one it was built with (it cannot know what the extra fields mean).
 */
#ifndef GRANPIPE_PLUGIN_ABI_H
#define GRANPIPE_PLUGIN_ABI_H

#include <stdint.h>

#define GP_ABI_MAJOR 1
/* Minor 1: RowKind::kVertex (7). Minor 2: gp_plugin_descriptor.layout.
 * Minor 3: gp_measure_entry.figures. Minor 4: gp_host_api.buffer_take/buffer_give. */
#define GP_ABI_MINOR 4
#define GP_ENTRY_SYMBOL "granpipe_plugin_entry_v1"

#ifdef __cplusplus
extern "C" {
#endif

/* What the plugin was built with. Compared field by field by the host. */
typedef struct gp_build_tag {
  uint32_t struct_size;
  char cxx_abi[16];   /* "itanium" */
  char stdlib[16];    /* "libstdc++" or "libc++" */
  int32_t cxx11_abi;  /* _GLIBCXX_USE_CXX11_ABI, -1 when not libstdc++ */
  int32_t index_bits; /* 8 * sizeof(size_t) */
  int32_t real_bits;  /* 8 * sizeof(double) */
  int32_t granpipe_major;
  int32_t granpipe_minor;
} gp_build_tag;

/* Result of an instance call. code 0 is success; message is NUL-terminated. */
typedef struct gp_status {
  int32_t code;
  char message[2048];
} gp_status;

enum gp_status_code { GP_OK = 0, GP_ERROR_INPUT = 1, GP_ERROR_COMPUTE = 2, GP_ERROR_INTERNAL = 3 };

typedef struct gp_column_info {
  const char* name;
  int32_t dtype; /* granpipe::DType */
  int32_t shape; /* granpipe::Shape */
  int32_t flags; /* bit 0: required; bit 1: finite (outputs: NaN/inf fail the frame) */
  const char* unit;
  const char* doc;
} gp_column_info;

typedef struct gp_port_info {
  const char* name;
  int32_t row_kind; /* granpipe::RowKind */
  uint32_t column_count;
  const gp_column_info* columns;
  const char* doc;
  int32_t optional; /* an input port the measure can do without */
} gp_port_info;

typedef struct gp_param_info {
  const char* name;
  int32_t type;              /* granpipe::ParamType */
  const char* default_value; /* as text: "2", "0.5", "true", "right" */
  const char* unit;
  int32_t has_min, has_max;
  double min, max;
  uint32_t choice_count;
  const char* const* choices;
  const char* doc;
} gp_param_info;

typedef struct gp_measure_entry {
  uint32_t struct_size;
  const char* id;
  const char* version;
  const char* author;
  const char* summary;
  const char* doc;
  uint32_t param_count;
  const gp_param_info* params;
  uint32_t input_count;
  const gp_port_info* inputs;
  uint32_t output_count;
  const gp_port_info* outputs;
  uint32_t summary_count;
  const gp_port_info* summary_outputs;
  /* params: const granpipe::ParamValues*. Returns an instance or NULL with st set. */
  void* (*create)(const void* params, gp_status* st);
  void (*destroy)(void* instance);
  /* frame: const FrameInfo*, inputs: const InputTables*, outputs: OutputTables*. */
  int32_t (*compute)(void* instance, const void* frame, const void* inputs, void* outputs,
                     gp_status* st);
  /* Returns a new granpipe::Reduction* (owned by the caller, who deletes it through
   * destroy_reduction), or NULL when the measure has none (st->code stays 0). */
  void* (*create_reduction)(void* instance, gp_status* st);
  void (*destroy_reduction)(void* reduction);
  int32_t (*accumulate)(void* reduction, const void* frame, const void* outputs, gp_status* st);
  int32_t (*merge)(void* reduction, const void* later, gp_status* st);
  int32_t (*finish)(const void* reduction, void* summary_outputs, gp_status* st);
  /* Minor 3: the measure's figure and polygon declarations (granpipe/figure.hpp's
   * figure_text); NULL or "" when it declares none. */
  const char* figures;
} gp_measure_entry;

typedef void (*gp_log_fn)(void* ctx, int32_t level, const char* message);
/* The host's large buffers (granpipe/large_buffer.hpp): take returns a block of at least
 * `bytes` on a 2 MiB boundary, or NULL when out of memory; give returns one (the same bytes). */
typedef void* (*gp_buffer_take_fn)(uint64_t bytes);
typedef void (*gp_buffer_give_fn)(void* block, uint64_t bytes);

typedef struct gp_host_api {
  uint32_t struct_size;
  void* ctx;
  gp_log_fn log;
  /* Minor 4: so that the process keeps one cache of freed large buffers, not one per plugin
   * (each shared object's copy of the header-only cache is its own). */
  gp_buffer_take_fn buffer_take;
  gp_buffer_give_fn buffer_give;
} gp_host_api;

typedef struct gp_plugin_descriptor {
  uint32_t struct_size;
  uint32_t abi_major;
  uint32_t abi_minor;
  gp_build_tag build_tag;
  const char* library_name;
  uint32_t measure_count;
  const gp_measure_entry* measures;
  /* Called once after the checks pass; non-zero refuses the load with st->message. */
  int32_t (*init)(const gp_host_api* host, gp_status* st);
  /* Minor 2: granpipe::abi_layout_text() as the plugin was compiled; must equal the host's. */
  const char* layout;
} gp_plugin_descriptor;

typedef const gp_plugin_descriptor* (*gp_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* GRANPIPE_PLUGIN_ABI_H */
