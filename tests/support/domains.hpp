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
inline constexpr int kE2eFast = 60;
inline constexpr int kE2eFastCyclone = 61;
inline constexpr int kE2eCycloneFast = 62;
inline constexpr int kBidding = 63;
inline constexpr int kNoBids = 64;
inline constexpr int kAgentFails = 65;
inline constexpr int kSpy = 66;
inline constexpr int kDuplicates = 67;
inline constexpr int kDispatcherUnit = 68;
inline constexpr int kAgentLossRebid = 70;
inline constexpr int kAgentLossFail = 71;
inline constexpr int kCancel = 72;
inline constexpr int kResume = 73;
inline constexpr int kDaemonQueue = 74;
inline constexpr int kDaemonCancel = 75;
inline constexpr int kDaemonBadInput = 76;
inline constexpr int kDaemonPartitions = 77;
inline constexpr int kDaemonFacts = 78;
inline constexpr int kDaemonSigterm = 79;
inline constexpr int kDaemonClientLibrary = 80;
inline constexpr int kDaemonWireBase = 81;  // +0..3: (writer vendor, reader vendor)
inline constexpr int kDaemonDuplicates = 85;
inline constexpr int kDispatcherReuse = 87;
inline constexpr int kCtlNoDaemon = 88;
inline constexpr int kDaemonNamesake = 89;
inline constexpr int kDaemonDeadline = 91;
inline constexpr int kDaemonLossBase = 92;  // +0 Cyclone DDS, +1 Fast DDS
inline constexpr int kClientNoDaemon = 94;  // bad_input_test: parex-ctl with nobody serving
inline constexpr int kTooFewAgentsFast = 95;
inline constexpr int kTooFewAgentsCyclone = 96;
inline constexpr int kFixedBound = 97;
inline constexpr int kFairAwards = 98;
inline constexpr int kFirstCallBase = 100;  // +0..3: (executor vendor, agent vendor)
inline constexpr int kDaemonLargeAhead = 104;
inline constexpr int kAgentsInOneProcess = 105;
inline constexpr int kDispatcherLateBid = 106;
inline constexpr int kReplan = 107;
inline constexpr int kReplanLimit = 108;
inline constexpr int kDaemonPlans = 109;
inline constexpr int kDaemonReplans = 110;
inline constexpr int kReplanFinishes = 111;
inline constexpr int kGroot2 = 112;
inline constexpr int kWebView = 113;
inline constexpr int kGroot2Daemon = 114;
inline constexpr int kSecureFast = 115;
inline constexpr int kSecureCyclone = 116;
inline constexpr int kSecureDaemon = 117;
inline constexpr int kPlainWire = 118;
inline constexpr int kSecureWire = 119;
inline constexpr int kDiscoveryServer = 120;
inline constexpr int kImpostorFast = 121;
inline constexpr int kImpostorCyclone = 122;
inline constexpr int kKeepRunsFast = 124;
inline constexpr int kKeepRunsCyclone = 125;
inline constexpr int kTimedLiteral = 126;
inline constexpr int kDaemonRestartFast = 127;
inline constexpr int kDaemonRestartCyclone = 128;
inline constexpr int kDispatcherRevive = 129;
inline constexpr int kAgentQueue = 130;
inline constexpr int kDispatcherUnacked = 131;
inline constexpr int kRotatingLongRun = 132;
inline constexpr int kAgentChannelBase = 133;  // +0..5: (writer vendor, reader vendor, partition)
inline constexpr int kAgentChannelRunBase = 139;  // +0 Fast DDS, +1 Cyclone DDS
inline constexpr int kDispatcherLostStart = 141;
inline constexpr int kVolatileLateJoinerBase = 142;  // +0..3: (writer vendor, reader vendor)
inline constexpr int kDispatcherAfter = 146;
inline constexpr int kRenewBase = 147;  // +0 Cyclone DDS peer, +1 Fast DDS peer
inline constexpr int kDaemonRenewCyclone = 149;  // the client on Cyclone DDS
inline constexpr int kDaemonRenewFast = 151;     // the client on Fast DDS
inline constexpr int kDispatcherFewBidders = 154;
// tests/CMakeLists.txt: bench.dds_rtt uses 90, bench.dispatch 69, bench.dispatch_secure 123, bench.daemon 86,
// bench.fleet 99, bench.keymap 153. parex-bench fleet's default is 150, soak's 152.

}  // namespace parex::test::domain
