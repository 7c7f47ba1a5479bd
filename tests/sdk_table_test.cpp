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
