// Tables of typed columns: the one data model on every DAG edge.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granpipe/dtype.hpp"
#include "granpipe/error.hpp"
#include "granpipe/large_buffer.hpp"
#include "granpipe/schema.hpp"

namespace granpipe {

/// One column: a contiguous, row-major array of rows x components elements of one dtype.
/// The storage is a plain byte buffer so that the C view of a column is (pointer, rows,
/// components, dtype) with no conversion.
class Column {
 public:
  template <class>
  friend struct AbiLayout;  // abi_layout.hpp reads the member offsets
  /// Storage whose elements are left uninitialised unless a value is given; large buffers come
  /// from large_buffer.hpp (huge pages, recycled between frames).
  template <class T>
  using DefaultInitAllocator = large_buffer::Allocator<T>;
  struct Uninitialized {};

  /// A zero-filled column.
  Column(std::string name, DType dtype, Shape shape, int components, std::size_t rows)
      : name_(std::move(name)),
        dtype_(dtype),
        shape_(shape),
        components_(components),
        rows_(rows),
        data_(rows * components * dtype_size(dtype), std::byte{0}) {}
  /// A column whose values are unspecified until written.
  Column(std::string name, DType dtype, Shape shape, int components, std::size_t rows,
         Uninitialized)
      : name_(std::move(name)),
        dtype_(dtype),
        shape_(shape),
        components_(components),
        rows_(rows),
        data_(rows * components * dtype_size(dtype)) {}

  const std::string& name() const { return name_; }
  DType dtype() const { return dtype_; }
  Shape shape() const { return shape_; }
  int components() const { return components_; }
  std::size_t rows() const { return rows_; }
  std::size_t size_bytes() const { return data_.size(); }
  const void* data() const { return data_.data(); }
  void* data() { return data_.data(); }

  /// Typed access; throws InternalError on a dtype mismatch (a wrong cast is a bug).
  template <class T>
  std::span<T> values() {
    check<T>();
    return {reinterpret_cast<T*>(data_.data()), rows_ * components_};
  }
  template <class T>
  std::span<const T> values() const {
    check<T>();
    return {reinterpret_cast<const T*>(data_.data()), rows_ * components_};
  }

  /// Row r as a C-components Eigen vector map (C = Eigen::Dynamic allowed).
  template <class T, int C = Eigen::Dynamic>
  Eigen::Map<const Eigen::Matrix<T, C, 1>> row(std::size_t r) const {
    return Eigen::Map<const Eigen::Matrix<T, C, 1>>(values<T>().data() + r * components_,
                                                    components_);
  }
  template <class T, int C = Eigen::Dynamic>
  Eigen::Map<Eigen::Matrix<T, C, 1>> row(std::size_t r) {
    return Eigen::Map<Eigen::Matrix<T, C, 1>>(values<T>().data() + r * components_, components_);
  }

 private:
  // Only through Table::resize, which keeps every column as long as its table: a column of
  // its own length is not something a plugin can make by resizing.
  friend class Table;
  /// Resizes to `rows` rows, keeping the leading rows.
  void resize(std::size_t rows) {
    rows_ = rows;
    data_.resize(rows * components_ * dtype_size(dtype_), std::byte{0});
  }

  template <class T>
  void check() const {
    if (dtype_of<T>() != dtype_)
      throw InternalError("table: column '" + name_ + "' is " + std::string(dtype_name(dtype_)) +
                          ", accessed as " + std::string(dtype_name(dtype_of<T>())));
  }
  std::string name_;
  DType dtype_;
  Shape shape_;
  int components_;
  std::size_t rows_;
  std::vector<std::byte, DefaultInitAllocator<std::byte>> data_;
};

/// A row kind, a row count and named columns, all of that row count. Columns keep their
/// insertion order (sinks write them in that order, so outputs are reproducible).
class Table {
 public:
  template <class>
  friend struct AbiLayout;  // abi_layout.hpp reads the member offsets
  Table() = default;
  Table(RowKind kind, std::size_t rows, int dim = 3) : kind_(kind), rows_(rows), dim_(dim) {}

  RowKind row_kind() const { return kind_; }
  std::size_t rows() const { return rows_; }
  /// The dimension that Vector/Tensor columns resolve against.
  int dim() const { return dim_; }
  const std::vector<Column>& columns() const { return columns_; }
  /// The columns, to write their values: a span, so that none is added or removed but by
  /// add()/add_raw(), which size it to the table.
  std::span<Column> columns() { return columns_; }

  bool has(std::string_view name) const { return find(name) != nullptr; }

  const Column* find(std::string_view name) const {
    for (const auto& c : columns_)
      if (c.name() == name) return &c;
    return nullptr;
  }
  Column* find(std::string_view name) {
    for (auto& c : columns_)
      if (c.name() == name) return &c;
    return nullptr;
  }

  /// @throws InputError naming the column and the columns that exist.
  const Column& column(std::string_view name) const {
    if (auto* c = find(name)) return *c;
    throw InputError("table: no column '" + std::string(name) + "' (have: " + names() + ")");
  }
  Column& column(std::string_view name) {
    return const_cast<Column&>(static_cast<const Table*>(this)->column(name));
  }

  /// Adds (or replaces) a zero-filled column and returns it.
  Column& add(std::string name, DType dtype, Shape shape = Shape::kScalar) {
    return add_raw(std::move(name), dtype, shape, shape_components(shape, dim_));
  }
  /// Adds a column with an explicit component count (e.g. a fixed-width shift of 3).
  Column& add_raw(std::string name, DType dtype, Shape shape, int components) {
    if (auto* c = find(name)) {
      *c = Column(std::move(name), dtype, shape, components, rows_);
      return *c;
    }
    columns_.emplace_back(std::move(name), dtype, shape, components, rows_);
    return columns_.back();
  }
  /// Adds (or replaces) a copy of a column of another table with as many rows.
  /// @throws InternalError when its row count is not the table's.
  Column& add_copy(const Column& c) {
    if (c.rows() != rows_)
      throw InternalError("table: column '" + c.name() + "' has " + std::to_string(c.rows()) +
                          " rows, the table " + std::to_string(rows_));
    if (auto* old = find(c.name())) return *old = c;
    columns_.push_back(c);
    return columns_.back();
  }
  /// Adds (or replaces) a column whose values the caller must write, every one of them.
  Column& add_uninitialized(std::string name, DType dtype, Shape shape, int components) {
    Column c(name, dtype, shape, components, rows_, Column::Uninitialized{});
    if (auto* old = find(name)) return *old = std::move(c);
    columns_.push_back(std::move(c));
    return columns_.back();
  }
  /// Typed convenience: adds a column and returns its values.
  template <class T>
  std::span<T> add_values(std::string name, Shape shape = Shape::kScalar) {
    return add(std::move(name), dtype_of<T>(), shape).template values<T>();
  }

  /// Resizes every column (used by readers that learn the row count late).
  void resize(std::size_t rows) {
    rows_ = rows;
    for (auto& c : columns_) c.resize(rows);
  }

  /// Comma-separated column names, for messages.
  std::string names() const {
    std::string s;
    for (const auto& c : columns_) s += (s.empty() ? "" : ", ") + c.name();
    return s.empty() ? "none" : s;
  }

 private:
  RowKind kind_ = RowKind::kFrame;
  std::size_t rows_ = 0;
  int dim_ = 3;
  std::vector<Column> columns_;
};

/// A one-row frame table from name/value pairs, the usual shape of per-frame scalars.
inline Table make_frame_scalars(const std::vector<std::pair<std::string, double>>& values) {
  Table t(RowKind::kFrame, 1);
  for (const auto& [name, v] : values) t.add_values<double>(name)[0] = v;
  return t;
}

/// Writes matrix m into row r of a tensor column's values, row-major as dtype.hpp fixes it.
template <class Derived>
void put_tensor(std::span<double> values, std::size_t r, const Eigen::MatrixBase<Derived>& m) {
  const auto rows = m.rows(), cols = m.cols();
  double* out = values.data() + r * static_cast<std::size_t>(rows * cols);
  for (Eigen::Index p = 0; p < rows; ++p)
    for (Eigen::Index q = 0; q < cols; ++q) out[p * cols + q] = m(p, q);
}
/// Reads row r of a D x D tensor column's values (row-major).
template <int D>
Eigen::Matrix<double, D, D> get_tensor(std::span<const double> values, std::size_t r) {
  return Eigen::Map<const Eigen::Matrix<double, D, D, D == 1 ? Eigen::ColMajor : Eigen::RowMajor>>(
      values.data() + r * D * D);
}

/// Builds a frame table (one row) of scalars, vectors and tensors, in the order added:
///   FrameRow row(d); row.add("alpha_bar", a).add("fabric", fbar);
/// A column vector becomes a vector column, a square matrix a tensor column (row-major).
class FrameRow {
 public:
  explicit FrameRow(int dim) : table_(RowKind::kFrame, 1, dim) {}
  FrameRow& add(std::string name, double v) {
    table_.add_values<double>(std::move(name))[0] = v;
    return *this;
  }
  template <class Derived>
  FrameRow& add(std::string name, const Eigen::MatrixBase<Derived>& m) {
    const Shape shape = m.cols() == 1 ? Shape::kVector : Shape::kTensor;
    if (shape_components(shape, table_.dim()) != m.size())
      throw InternalError("frame row: '" + name + "' has " + std::to_string(m.size()) +
                          " values, a " + std::string(shape_name(shape)) + " in " +
                          std::to_string(table_.dim()) + "D has " +
                          std::to_string(shape_components(shape, table_.dim())));
    put_tensor(table_.add_values<double>(std::move(name), shape), 0, m);
    return *this;
  }
  FrameRow& add(const std::vector<std::pair<std::string, double>>& values) {
    for (const auto& [n, v] : values) add(n, v);
    return *this;
  }
  Table take() { return std::move(table_); }

 private:
  Table table_;
};

}  // namespace granpipe
