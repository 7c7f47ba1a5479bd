// The Measure interface: what a plugin implements.
//
// Lifecycle: declare (a static MeasureSpec) -> configure (the constructor receives validated
// ParamValues) -> compute(frame) on worker threads -> optional cross-frame Reduction
// (accumulate per frame, merge in frame order, finish once).
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granpipe/error.hpp"
#include "granpipe/frame.hpp"
#include "granpipe/param.hpp"
#include "granpipe/schema.hpp"
#include "granpipe/table.hpp"

namespace granpipe {

/// Everything the host needs to list, describe and validate a measure without an instance.
struct MeasureSpec {
  std::string id;       ///< unique plugin id, lowercase, e.g. "coordination"
  std::string version;  ///< the measure's own version, e.g. "1.0.0"
  std::string author;
  std::string summary;  ///< one line
  std::string doc;      ///< a paragraph: formula, paper equation, edge cases
  std::vector<ParamSpec> params;
  std::vector<TableSpec> inputs;           ///< ports fed from the frame or other nodes' outputs
  std::vector<TableSpec> outputs;          ///< per-frame output tables
  std::vector<TableSpec> summary_outputs;  ///< tables the Reduction's finish() returns
};

/// The input tables of one compute call, by port name. Optional inputs may be absent.
class InputTables {
 public:
  template <class>
  friend struct AbiLayout;  // abi_layout.hpp reads the member offsets
  void set(std::string port, const Table* t) { tables_.emplace_back(std::move(port), t); }
  const Table* find(std::string_view port) const {
    for (const auto& [n, t] : tables_)
      if (n == port) return t;
    return nullptr;
  }
  /// @throws InputError when the port was not connected.
  const Table& get(std::string_view port) const {
    if (auto* t = find(port)) return *t;
    throw InputError("input '" + std::string(port) + "' is not connected");
  }

 private:
  std::vector<std::pair<std::string, const Table*>> tables_;
};

/// The output tables a compute call produces, by port name, in declaration order.
class OutputTables {
 public:
  template <class>
  friend struct AbiLayout;  // abi_layout.hpp reads the member offsets
  /// Stores t under port (replacing any earlier table of that name) and returns it.
  Table& set(std::string port, Table t) {
    for (auto& [n, old] : tables_)
      if (n == port) return old = std::move(t);
    tables_.emplace_back(std::move(port), std::move(t));
    return tables_.back().second;
  }
  const Table* find(std::string_view port) const {
    for (const auto& [n, t] : tables_)
      if (n == port) return &t;
    return nullptr;
  }
  const std::vector<std::pair<std::string, Table>>& all() const { return tables_; }
  std::vector<std::pair<std::string, Table>>& all() { return tables_; }

 private:
  std::vector<std::pair<std::string, Table>> tables_;
};

/// Cross-frame reduction state. The host creates one per frame, calls accumulate with that
/// frame's outputs (on a worker), then merges the per-frame states into a running one in
/// frame order, so the result does not depend on the thread count.
class Reduction {
 public:
  virtual ~Reduction() = default;
  virtual void accumulate(const FrameInfo& frame, const OutputTables& outputs) = 0;
  /// Folds `later` (covering frames after this one's) into this state.
  virtual void merge(const Reduction& later) = 0;
  /// The summary tables, named as MeasureSpec::summary_outputs declares.
  virtual OutputTables finish() const = 0;
};

/// A measure instance. The host creates one instance per worker thread, so compute may use
/// members as scratch; it must otherwise be a pure function of the frame and its inputs.
/// Throw any granpipe::Error (or std::exception) on failure; the SDK's trampoline turns it
/// into a status and the host reports it with the node and frame.
class Measure {
 public:
  virtual ~Measure() = default;
  virtual void compute(const FrameInfo& frame, const InputTables& inputs,
                       OutputTables& outputs) = 0;
  /// A fresh reduction state, or nullptr when the measure has no cross-frame summary.
  virtual std::unique_ptr<Reduction> make_reduction() const { return nullptr; }
};

}  // namespace granpipe
