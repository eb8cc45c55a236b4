#include "gt/knn_grid.h"

#include <random>

#include <gtest/gtest.h>

namespace dimkit::gt {
namespace {

// Clustered points with exact duplicates and a sparse background, so rings must grow.
TEST(ImageKnn, EqualsBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> pos(0, 500), jitter(-2, 2);
  std::vector<float> u, v;
  for (int c = 0; c < 20; ++c) {
    const float cu = pos(rng), cv = pos(rng);
    for (int k = 0; k < 100; ++k) { u.push_back(cu + jitter(rng)); v.push_back(cv + jitter(rng)); }
  }
  for (int k = 0; k < 300; ++k) { u.push_back(pos(rng)); v.push_back(pos(rng)); }
  for (int k = 0; k < 10; ++k) { u.push_back(u[k]); v.push_back(v[k]); }  // duplicates
  std::vector<uint32_t> active;
  for (uint32_t i = 0; i < u.size(); i += (i % 7 == 0) ? 2 : 1) active.push_back(i);  // a subset
  for (double cell : {0.0, 0.3, 7.0, 80.0}) {
    const ImageKnn knn(u, v, active, cell);
    std::vector<uint32_t> nb;
    std::vector<float> d2, ref;
    for (uint32_t i : active) {
      knn.Query(i, 27, &nb, &d2);
      BruteKnn(u, v, active, i, 27, &ref);
      ASSERT_EQ(d2, ref) << "point " << i << " cell " << cell;
      for (uint32_t j : nb) EXPECT_NE(j, i);
    }
  }
}

TEST(ImageKnn, RadiusFindsEverythingWithin) {
  std::vector<float> u = {0, 1, 2, 3, 10}, v = {0, 0, 0, 0, 0};
  const ImageKnn knn(u, v, {}, 1.0);
  std::vector<uint32_t> out;
  knn.Radius(1.5f, 0, 1.5f, &out);
  std::sort(out.begin(), out.end());
  EXPECT_EQ(out, (std::vector<uint32_t>{0, 1, 2, 3}));
}

}  // namespace
}  // namespace dimkit::gt
