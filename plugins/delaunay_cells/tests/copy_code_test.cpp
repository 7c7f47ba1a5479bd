// delaunay_cells' copy codes (copy_code.hpp): every image the margin allows comes back as it
// went in, and the codes order as the (row, image) tuples do.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <tuple>
#include <vector>

#include "../copy_code.hpp"

namespace {

using granpipe::plugins::CopyCode;

template <int D>
void round_trip_and_order() {
  using Code = CopyCode<D>;
  using IV = typename Code::IV;
  std::vector<std::pair<std::array<long long, D + 1>, std::uint64_t>> all;
  for (const std::size_t a :
       {std::size_t{0}, std::size_t{1}, std::size_t{77}, std::size_t{1} << 40}) {
    IV m = IV::Constant(-4);
    while (true) {
      const std::uint64_t c = Code::encode(a, m);
      EXPECT_EQ(Code::row(c), a);
      EXPECT_EQ(Code::image(c), m);
      EXPECT_EQ(Code::original(c), m.isZero());
      std::array<long long, D + 1> tuple;
      tuple[0] = static_cast<long long>(a);
      for (int q = 0; q < D; ++q) tuple[q + 1] = m[q];
      all.emplace_back(tuple, c);
      int q = 0;
      for (; q < D; ++q) {
        if (++m[q] <= 4) break;
        m[q] = -4;
      }
      if (q == D) break;
    }
  }
  std::sort(all.begin(), all.end());  // by the tuples
  for (std::size_t k = 1; k < all.size(); ++k) EXPECT_LT(all[k - 1].second, all[k].second);
}

TEST(CopyCode, EveryImageOfTheMarginRoundTripsAndTheCodesOrderAsTheTuples) {
  round_trip_and_order<2>();
  round_trip_and_order<3>();
}

}  // namespace
