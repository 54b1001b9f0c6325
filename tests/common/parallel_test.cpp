#include "common/parallel.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace arthro {
namespace {

TEST(ParallelFor, visits_every_index_once) {
  std::vector<int> hits(100000, 0);
  parallel_for(hits.size(), [&](std::size_t b, std::size_t e) { for (std::size_t i = b; i < e; ++i) ++hits[i]; }, 4);
  for (const int h : hits) ASSERT_EQ(h, 1);
}

TEST(ParallelTasks, visits_every_index_once_even_for_few_tasks) {
  std::vector<int> hits(7, 0);
  parallel_tasks(hits.size(), [&](std::size_t i) { ++hits[i]; }, 3);
  for (const int h : hits) EXPECT_EQ(h, 1);
  parallel_tasks(0, [&](std::size_t) { FAIL(); }, 3);
}

TEST(ParallelTasks, rethrows_the_first_exception_after_joining) {
  EXPECT_THROW(parallel_tasks(50, [](std::size_t i) { if (i == 13) throw std::runtime_error("row 13"); }, 2), std::runtime_error);
}

}  // namespace
}  // namespace arthro
