// The layout of every C++ type that crosses the plugin boundary by pointer (FrameInfo, Cell,
// InputTables, OutputTables, Table, Column, ParamValues, and the standard and Eigen types they
// hold), as text: size, alignment and member offsets of each. A plugin's descriptor carries
// the text it was compiled with, and the host refuses a plugin whose text differs from its
// own (SDK headers with one member more, another Eigen alignment, ...), naming the first type
// that differs: the build tag pins the compiler and the library, this pins the headers.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granpipe/cell.hpp"
#include "granpipe/frame.hpp"
#include "granpipe/measure.hpp"
#include "granpipe/param.hpp"
#include "granpipe/table.hpp"

namespace granpipe {

/// Befriended by each boundary type with private members, so that their offsets are read
/// here. Specialised below for each of them.
template <class T>
struct AbiLayout;

namespace detail {
inline std::string layout_entry(const char* name, std::size_t size, std::size_t align,
                                std::initializer_list<std::size_t> offsets = {}) {
  std::string s = std::string(name) + " " + std::to_string(size) + "/" + std::to_string(align);
  const char* sep = " @";
  for (const std::size_t o : offsets) {
    s += sep + std::to_string(o);
    sep = ",";
  }
  return s;
}
#define GRANPIPE_LAYOUT_OF(T) ::granpipe::detail::layout_entry(#T, sizeof(T), alignof(T)
}  // namespace detail

// offsetof on a class that is not standard-layout (one holding a std::string) is
// conditionally supported; GCC and Clang support it, and warn.
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Winvalid-offsetof"
#endif
template <>
struct AbiLayout<Column> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(Column),
           {offsetof(Column, name_), offsetof(Column, dtype_), offsetof(Column, shape_),
            offsetof(Column, components_), offsetof(Column, rows_), offsetof(Column, data_)});
  }
};
template <>
struct AbiLayout<Table> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(Table), {offsetof(Table, kind_), offsetof(Table, rows_),
                                       offsetof(Table, dim_), offsetof(Table, columns_)});
  }
};
template <>
struct AbiLayout<Cell> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(Cell), {offsetof(Cell, dim_), offsetof(Cell, h_),
                                      offsetof(Cell, hinv_), offsetof(Cell, origin_),
                                      offsetof(Cell, periodic_)});
  }
};
template <>
struct AbiLayout<InputTables> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(InputTables), {offsetof(InputTables, tables_)});
  }
};
template <>
struct AbiLayout<OutputTables> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(OutputTables), {offsetof(OutputTables, tables_)});
  }
};
template <>
struct AbiLayout<ParamValues> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(ParamValues), {offsetof(ParamValues, values_)});
  }
};
template <>
struct AbiLayout<FrameInfo> {
  static std::string text() {
    return GRANPIPE_LAYOUT_OF(FrameInfo),
           {offsetof(FrameInfo, index), offsetof(FrameInfo, step), offsetof(FrameInfo, time),
            offsetof(FrameInfo, dim), offsetof(FrameInfo, cell),
            offsetof(FrameInfo, cell_velocity_gradient), offsetof(FrameInfo, rates),
            offsetof(FrameInfo, rate_steps), offsetof(FrameInfo, mean_velocity_gradient),
            offsetof(FrameInfo, mean_field)});
  }
};
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

/// The whole layout text, "; "-separated entries, the same in host and plugin when their
/// headers, compiler and flags agree.
inline std::string abi_layout_text() {
  using OptMat = std::optional<Eigen::Matrix3d>;
  using ParamMap = std::map<std::string, ParamValue>;
  const std::vector<std::string> entries = {
      AbiLayout<FrameInfo>::text(),
      AbiLayout<Cell>::text(),
      AbiLayout<InputTables>::text(),
      AbiLayout<OutputTables>::text(),
      AbiLayout<Table>::text(),
      AbiLayout<Column>::text(),
      AbiLayout<ParamValues>::text(),
      GRANPIPE_LAYOUT_OF(ParamValue)),
      GRANPIPE_LAYOUT_OF(ParamMap)),
      GRANPIPE_LAYOUT_OF(std::string)),
      GRANPIPE_LAYOUT_OF(std::vector<Column>)),
      GRANPIPE_LAYOUT_OF(Eigen::Matrix3d)),
      GRANPIPE_LAYOUT_OF(OptMat)),
  };
  std::string s;
  for (const auto& e : entries) s += (s.empty() ? "" : "; ") + e;
  return s;
}
#undef GRANPIPE_LAYOUT_OF

/// The first entry where two layout texts differ, as "plugin X; host Y" (empty when equal).
inline std::string abi_layout_difference(const std::string& plugin, const std::string& host) {
  auto split = [](const std::string& t) {
    std::vector<std::string> v;
    std::size_t at = 0;
    while (at <= t.size()) {
      std::size_t end = t.find("; ", at);
      if (end == std::string::npos) end = t.size();
      v.push_back(t.substr(at, end - at));
      at = end + 2;
    }
    return v;
  };
  const auto p = split(plugin), h = split(host);
  for (std::size_t k = 0; k < std::max(p.size(), h.size()); ++k) {
    const std::string a = k < p.size() ? p[k] : "(none)", b = k < h.size() ? h[k] : "(none)";
    if (a != b) return "plugin " + a + "; host " + b;
  }
  return "";
}

}  // namespace granpipe
