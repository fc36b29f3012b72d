// Assertions shared by the bus tests: every expected sample arrived once, intact.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

#include "collector.hpp"
#include "wire_samples.hpp"

namespace parex::test {

template <class T>
void expect_exactly(const std::vector<T>& expected, std::vector<T> got, const char* topic) {
  std::erase_if(got, [](const T& s) { return is_sentinel(s); });
  EXPECT_EQ(got.size(), expected.size()) << topic;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(std::count(got.begin(), got.end(), expected[i]), 1) << topic << " sample " << i << " missing or altered";
  }
}

template <class T>
bool wait_for_real(Collector<T>& c, std::size_t n, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (c.count_if([](const T& s) { return !is_sentinel(s); }) < n) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// True once a sentinel arrived on every topic: the readers are in sync with the writers.
inline bool wait_for_sentinels(AllTopicsCollector& c, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  auto seen = [](auto& col) { return col.count_if([](const auto& s) { return is_sentinel(s); }) > 0; };
  while (!(seen(c.calls) && seen(c.bids) && seen(c.statuses) && seen(c.agents) && seen(c.plans))) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

inline void wait_and_expect_all_topics(AllTopicsCollector& c, std::chrono::milliseconds timeout) {
  EXPECT_TRUE(wait_for_real(c.calls, sample_calls().size(), timeout));
  EXPECT_TRUE(wait_for_real(c.bids, sample_bids().size(), timeout));
  EXPECT_TRUE(wait_for_real(c.statuses, sample_statuses().size(), timeout));
  EXPECT_TRUE(wait_for_real(c.agents, sample_agents().size(), timeout));
  EXPECT_TRUE(wait_for_real(c.plans, sample_plans().size(), timeout));
  expect_exactly(sample_calls(), c.calls.samples(), "parex/call");
  expect_exactly(sample_bids(), c.bids.samples(), "parex/bid");
  expect_exactly(sample_statuses(), c.statuses.samples(), "parex/status");
  expect_exactly(sample_agents(), c.agents.samples(), "parex/agent");
  expect_exactly(sample_plans(), c.plans.samples(), "parex/plan");
}

}  // namespace parex::test
