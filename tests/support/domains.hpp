// DDS domain ids of the tests: one per test, so that tests run in parallel never meet.
// Keep this the only place that hands them out.
#pragma once

namespace parex::test::domain {

inline constexpr int kRoundTripFast = 10;
inline constexpr int kRoundTripCyclone = 11;
inline constexpr int kRoundTripInProcessMixed = 12;
inline constexpr int kLateJoinerBase = 20;   // +0..3: (writer vendor, reader vendor)
inline constexpr int kCrossVendorBase = 30;  // +0..3
inline constexpr int kLivelinessBase = 40;   // +0..3
inline constexpr int kBoundsCheck = 50;
inline constexpr int kPartitions = 51;

}  // namespace parex::test::domain
