#include <gtest/gtest.h>

#include "granpipe/param.hpp"
#include "granpipe/table.hpp"

using namespace granpipe;

TEST(TableTest, TypedColumnsAndRowMaps) {
  Table t(RowKind::kParticle, 3, 2);
  auto pos = t.add_values<double>("position", Shape::kVector);
  for (int k = 0; k < 6; ++k) pos[k] = k;
  EXPECT_EQ(t.column("position").components(), 2);
  const auto row2 = t.column("position").row<double, 2>(2);
  EXPECT_DOUBLE_EQ(row2[1], 5.0);
  EXPECT_THROW(t.column("position").values<std::int64_t>(), InternalError);
  EXPECT_THROW(t.column("velocity"), InputError);
  t.add_values<std::int32_t>("n");
  EXPECT_EQ(t.names(), "position, n");
  t.resize(5);
  EXPECT_EQ(t.column("n").rows(), 5u);
  Table a(RowKind::kParticle, 1, 2);
  EXPECT_EQ(a.add("omega", DType::kFloat64, Shape::kAxial).components(), 1);
  Table b(RowKind::kParticle, 1, 3);
  EXPECT_EQ(b.add("omega", DType::kFloat64, Shape::kAxial).components(), 3);
  EXPECT_EQ(b.add("stress", DType::kFloat64, Shape::kTensor).components(), 9);
}

TEST(ParamTest, ChecksTypesRangesAndChoices) {
  ParamSpec p{"min_contacts", ParamType::kInt, std::int64_t{2}, "", 1.0, 10.0, {}, ""};
  EXPECT_EQ(check_param(p, std::int64_t{3}), "");
  EXPECT_EQ(check_param(p, std::int64_t{0}), "must be >= 1 (got 0)");
  EXPECT_EQ(check_param(p, 2.5), "must be an integer (got 2.5)");
  ParamSpec s{"mode", ParamType::kString, std::string("a"), "", {}, {}, {"a", "b"}, ""};
  EXPECT_EQ(check_param(s, std::string("c")), "must be one of a, b (got c)");
  ParamSpec f{"tol", ParamType::kFloat, 0.5, "", 0.0, {}, {}, ""};
  EXPECT_EQ(check_param(f, std::int64_t{1}), "");  // an integer literal is a fine float
  EXPECT_NE(check_param(f, std::numeric_limits<double>::infinity()), "");
}

// A table's columns stay as long as the table: Column::resize is the table's alone (a
// compile error for a plugin), the mutable view of the columns is a span (nothing added or
// removed past add()), and a copied column of another length is refused.
TEST(SdkTable, ColumnsCannotBeResizedApartFromTheirTable) {
  static_assert(!std::is_same_v<decltype(std::declval<Table&>().columns()), std::vector<Column>&>);
  Table t(RowKind::kParticle, 4, 2);
  t.add_values<double>("a");
  t.add_values<double>("b", Shape::kVector);
  t.resize(6);
  for (const Column& c : t.columns()) EXPECT_EQ(c.rows(), 6u) << c.name();
  Table other(RowKind::kParticle, 5, 2);
  other.add_values<double>("c");
  EXPECT_THROW(t.add_copy(other.column("c")), InternalError);
  Table same(RowKind::kParticle, 6, 2);
  same.add_values<double>("c")[5] = 7;
  EXPECT_EQ(t.add_copy(same.column("c")).values<double>()[5], 7.0);
}
