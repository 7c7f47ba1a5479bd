// Element types and column shapes of table columns.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

namespace granpipe {

/// Element type of a column. The numeric values are part of the plugin ABI: only append.
enum class DType : std::int32_t { kFloat64 = 0, kInt32 = 1, kInt64 = 2, kUInt8 = 3 };

/// Logical shape of one row's value. Vector and Tensor resolve against the frame dimension d
/// (d and d*d components, tensors row-major: T(p,q) at p*d+q). Part of the ABI: only append.
/// kAxial is an axial vector such as angular velocity: 1 component (the z part) in 2D, 3 in 3D.
enum class Shape : std::int32_t { kScalar = 0, kVector = 1, kTensor = 2, kAxial = 3 };

inline std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::kFloat64:
    case DType::kInt64:
      return 8;
    case DType::kInt32:
      return 4;
    case DType::kUInt8:
      return 1;
  }
  return 0;
}

inline std::string_view dtype_name(DType t) {
  switch (t) {
    case DType::kFloat64:
      return "float64";
    case DType::kInt32:
      return "int32";
    case DType::kInt64:
      return "int64";
    case DType::kUInt8:
      return "uint8";
  }
  return "?";
}

inline std::string_view shape_name(Shape s) {
  switch (s) {
    case Shape::kScalar:
      return "scalar";
    case Shape::kVector:
      return "vector";
    case Shape::kTensor:
      return "tensor";
    case Shape::kAxial:
      return "axial";
  }
  return "?";
}

/// Components of one row for a shape in dimension d.
inline int shape_components(Shape s, int d) {
  switch (s) {
    case Shape::kScalar:
      return 1;
    case Shape::kVector:
      return d;
    case Shape::kTensor:
      return d * d;
    case Shape::kAxial:
      return d == 2 ? 1 : 3;
  }
  return 1;
}

/// The DType of a C++ element type; a compile error for anything else.
template <class T>
constexpr DType dtype_of() {
  if constexpr (std::is_same_v<T, double>)
    return DType::kFloat64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return DType::kInt32;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return DType::kInt64;
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return DType::kUInt8;
  else
    static_assert(sizeof(T) == 0, "unsupported column element type");
}

}  // namespace granpipe
