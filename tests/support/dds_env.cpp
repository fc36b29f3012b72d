// gtest main for tests that use DDS: every process they start stays on loopback.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  const std::string dir = PAREX_SOURCE_DIR "/configs/dds";
  setenv("CYCLONEDDS_URI", ("file://" + dir + "/cyclonedds-loopback.xml").c_str(), 1);
  setenv("FASTRTPS_DEFAULT_PROFILES_FILE", (dir + "/fastdds-loopback.xml").c_str(), 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
