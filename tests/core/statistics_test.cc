#include "core/statistics.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace dimkit {
namespace {

// The definition, by a full sort.
double SortedMedian(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(MedianInPlace, EvenCountsTakeTheMeanOfTheTwoMiddleValues) {
  std::vector<float> even = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(MedianInPlace(&even), 2.5);  // not 3 (upper) nor 2 (lower)
  std::vector<double> d = {10, 0, 7, 3, 8, 1};
  EXPECT_DOUBLE_EQ(MedianInPlace(&d), 5.0);
  std::vector<float> odd = {5, 1, 9};
  EXPECT_DOUBLE_EQ(MedianInPlace(&odd), 5.0);
  std::vector<float> none;
  EXPECT_TRUE(std::isnan(MedianInPlace(&none)));
}

TEST(MedianInPlace, AgreesWithASortOnRandomVectorsOfEveryParity) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 3);
  for (size_t size = 1; size < 60; ++size) {
    std::vector<double> v(size);
    for (double& x : v) x = std::round(n(rng) * 4) / 4;  // ties on purpose
    std::vector<float> f(v.begin(), v.end());
    std::vector<double> copy = v;
    EXPECT_DOUBLE_EQ(MedianInPlace(&copy), SortedMedian(v)) << size;
    EXPECT_DOUBLE_EQ(MedianInPlace(&f), SortedMedian(v)) << size;
  }
}

TEST(Nmad, IsScaledMedianAbsoluteDeviationFromTheMedian) {
  // median (3 + 4) / 2 = 3.5; |e - 3.5| = 2.5 1.5 0.5 0.5 6.5 2.5 -> median (1.5 + 2.5) / 2 = 2.
  EXPECT_NEAR(Nmad({1, 2, 3, 4, 10, 6}), 1.4826 * 2, 1e-12);
  EXPECT_TRUE(std::isnan(Nmad({})));
  // A Gaussian's NMAD is its sigma.
  std::mt19937 rng(3);
  std::normal_distribution<float> g(5, 0.7f);
  std::vector<float> e(200001);
  for (float& x : e) x = g(rng);
  EXPECT_NEAR(Nmad(e), 0.7, 0.01);
}

}  // namespace
}  // namespace dimkit
