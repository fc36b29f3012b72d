// Hands each test process a block of DDS domain ids: a lock file per block, taken with flock.
#include "domains.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

namespace parex::test::domain {
namespace {

constexpr int kBlocks = (kLastPooled - kFirstPooled + 1) / kBlockSize;
static_assert(kBlocks >= 4, "room for a few tests at once");

std::string lock_dir() {
  const char* tmp = std::getenv("TMPDIR");
  return std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/parex-test-domains";
}

// The lock stays with the open file: it is never closed, and children inherit it (no
// O_CLOEXEC), so a block is free again only once every process that may use it is gone.
bool try_block(const std::string& dir, int block) {
  const std::string path = dir + "/block-" + std::to_string(kFirstPooled + block * kBlockSize);
  const int fd = ::open(path.c_str(), O_RDONLY | O_CREAT, 0666);  // flock needs no write access: any user can take it
  if (fd < 0) return false;
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return true;
  ::close(fd);
  return false;
}

int take_block() {
  const std::string dir = lock_dir();
  ::mkdir(dir.c_str(), 0777);  // may exist already
  ::chmod(dir.c_str(), 01777);  // shared by users, like /tmp (fails harmlessly if not ours)
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  // Start at a block of our own so that tests started together do not all try block 0 first.
  const int first = static_cast<int>(::getpid()) % kBlocks;
  for (;;) {
    for (int i = 0; i < kBlocks; ++i) {
      const int block = (first + i) % kBlocks;
      if (try_block(dir, block)) return kFirstPooled + block * kBlockSize;
    }
    if (std::chrono::steady_clock::now() > give_up) {
      std::fprintf(stderr,
                   "no free block of DDS domain ids in %d..%d for 2 minutes (locks in %s): are more than %d DDS tests "
                   "running at once?\n",
                   kFirstPooled, kLastPooled, dir.c_str(), kBlocks);
      std::exit(1);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

}  // namespace

int id(int offset) {
  if (offset < 0 || offset >= kBlockSize) {
    std::fprintf(stderr, "test domain offset %d is outside the block (0..%d)\n", offset, kBlockSize - 1);
    std::abort();
  }
  static const int base = take_block();
  return base + offset;
}

}  // namespace parex::test::domain
