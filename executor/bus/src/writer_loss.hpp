// Private: remembers which remote writer last published each instance, so that a lost
// writer (liveliness lease expired, or the writer went away) can be reported per key.
#pragma once

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "parex/bus/bus.hpp"

namespace parex::bus {

template <class T>
class WriterLossTracker {
 public:
  // `writer` is the vendor's publication handle, as bytes.
  void record(const std::string& writer, const T& sample) {
    const std::string key = instance_key(sample);
    std::lock_guard lock(mutex_);
    auto owner = owner_.find(key);
    if (owner != owner_.end() && owner->second != writer) by_writer_[owner->second].erase(key);
    owner_[key] = writer;
    by_writer_[writer].insert_or_assign(key, sample);
  }

  // The last samples of every instance the writer owned; forgets them.
  std::vector<T> lose(const std::string& writer) {
    std::lock_guard lock(mutex_);
    std::vector<T> lost;
    auto it = by_writer_.find(writer);
    if (it == by_writer_.end()) return lost;
    for (auto& [key, sample] : it->second) {
      lost.push_back(sample);
      owner_.erase(key);
    }
    by_writer_.erase(it);
    return lost;
  }

  // Forgets every writer (the reader was made again: their handles mean nothing now).
  void clear() {
    std::lock_guard lock(mutex_);
    by_writer_.clear();
    owner_.clear();
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::map<std::string, T>> by_writer_;
  std::map<std::string, std::string> owner_;
};

}  // namespace parex::bus
