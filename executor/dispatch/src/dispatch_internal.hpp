// What the dispatcher's source files share: the clock, the plan-time tolerance, how a step
// reads in a message, and the order of agent ids. Private to executor/dispatch/src.
#pragma once

#include <cctype>
#include <chrono>
#include <string>

#include "parex/bt/dispatcher.hpp"

namespace parex::dispatch::detail {

using Clock = std::chrono::steady_clock;

inline std::string describe(const bt::StepCall& c) {
  std::string s = "(" + c.action;
  for (const auto& a : c.args) s += " " + a;
  return s + ")";
}

inline constexpr double kSame = 1e-9;  // plan seconds: costs and times this close are equal

// Ids in natural order: "a2" before "a10" (a tie between equal offers must not favour the
// agents whose ids sort first as strings).
inline bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::size_t iz = i, jz = j;  // skip leading zeros
      while (iz + 1 < ie && a[iz] == '0') ++iz;
      while (jz + 1 < je && b[jz] == '0') ++jz;
      if (ie - iz != je - jz) return ie - iz < je - jz;
      const int c = a.compare(iz, ie - iz, b, jz, je - jz);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
  return a < b;
}

}  // namespace parex::dispatch::detail

namespace parex::dispatch {
using detail::Clock;
using detail::describe;
using detail::kSame;
using detail::natural_less;
}  // namespace parex::dispatch
