// Bounded memory for long-lived processes (a daemon serves run after run for days): a map
// that forgets its oldest entries past a bound, and a transient-local writer whose history
// holds the newest runs only.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "parex/bus/bus.hpp"

namespace parex::bus {

// Erases every entry of one run from a map keyed by (run id, step).
template <class Map>
void erase_run(Map& map, const std::string& run_id) {
  map.erase(map.lower_bound({run_id, std::numeric_limits<int>::min()}), map.upper_bound({run_id, std::numeric_limits<int>::max()}));
}

// The newest `keep` entries by first insertion; the oldest are forgotten first. A std::map's
// interface where it is used: find / end / count / at / try_emplace / operator[] / iteration
// (in key order).
template <class K, class V>
class RecentMap {
 public:
  using Map = std::map<K, V>;
  using iterator = typename Map::iterator;
  using const_iterator = typename Map::const_iterator;

  explicit RecentMap(std::size_t keep) : keep_(keep < 1 ? 1 : keep) {}

  iterator find(const K& key) { return entries_.find(key); }
  const_iterator find(const K& key) const { return entries_.find(key); }
  iterator begin() { return entries_.begin(); }
  iterator end() { return entries_.end(); }
  const_iterator begin() const { return entries_.begin(); }
  const_iterator end() const { return entries_.end(); }
  std::size_t count(const K& key) const { return entries_.count(key); }
  const V& at(const K& key) const { return entries_.at(key); }
  V& at(const K& key) { return entries_.at(key); }
  // The entry, or null.
  const V* get(const K& key) const {
    auto it = entries_.find(key);
    return it == entries_.end() ? nullptr : &it->second;
  }
  // Whether `key` was held and forgotten (the newest 10 x keep forgotten keys): a late repeat
  // of an old run must not come back in and push a newer one out.
  bool forgotten(const K& key) const { return gone_.count(key) > 0; }
  // As std::map's; a new entry past the bound forgets the oldest.
  std::pair<iterator, bool> try_emplace(const K& key, const V& value) {
    auto r = entries_.try_emplace(key, value);
    if (r.second) note(key);
    return r;
  }
  V& operator[](const K& key) { return try_emplace(key, V{}).first->second; }
  std::size_t size() const { return entries_.size(); }
  std::size_t bound() const { return keep_; }

 private:
  void note(const K& key) {
    order_.push_back(key);
    if (order_.size() > keep_) {  // keep_ >= 1: the oldest is never the one just made
      entries_.erase(order_.front());
      gone_.insert(order_.front());
      gone_order_.push_back(order_.front());
      order_.pop_front();
      if (gone_order_.size() > 10 * keep_) {
        gone_.erase(gone_order_.front());
        gone_order_.pop_front();
      }
    }
  }

  std::size_t keep_;
  Map entries_;
  std::deque<K> order_;
  std::set<K> gone_;
  std::deque<K> gone_order_;
};

// A writer of a keyed, transient-local topic whose history is bounded by the runs (or
// requests) it holds, not by the samples of one: every sample belongs to a group (its run
// id), and the writer holds at most `keep` groups. It writes through one of two generations of
// vendor writers; when the current one holds keep/2 groups it becomes the previous one, and
// the previous one is deleted: its instances leave every reader, and late joiners get only
// the newer runs. Deleting the writer is what both vendors' late joiners handle (docs/dds.md
// interoperability 5: unregister and dispose alone are not).
// A group that is still written to while others come and go (a long run beside many short
// ones) would lose the instances it has in the generation deleted: a group written to the
// generation that becomes the previous one, with instances in the one deleted, is copied whole
// (the last sample of each of its instances) into the new generation. The copy counts as one
// of the new generation's groups, not as a write: a group that then ends stays in that copy
// until it is deleted in turn.
template <class T>
class RotatingWriter final : public Writer<T> {
 public:
  RotatingWriter(Bus& bus, std::size_t keep, std::function<std::string(const T&)> group)
      : bus_(bus), per_generation_(keep < 2 ? 1 : (keep + 1) / 2), group_(std::move(group)) {
    current_.writer = bus.writer<T>();
  }

  void write(const T& sample) override {
    std::lock_guard lock(mutex_);
    const std::string g = group_(sample);
    if (!current_.groups.count(g) && current_.groups.size() >= per_generation_) rotate();
    current_.groups.insert(g);
    current_.written.insert(g);
    current_.writer->write(sample);
    current_.last[instance_key(sample)] = sample;
  }
  bool wait_for_acks(std::chrono::milliseconds timeout) override {
    std::lock_guard lock(mutex_);
    const bool a = current_.writer->wait_for_acks(timeout);
    return (previous_.writer ? previous_.writer->wait_for_acks(timeout) : true) && a;
  }
  int matched_readers() const override {
    std::lock_guard lock(mutex_);
    return current_.writer->matched_readers();
  }
  // The groups (runs) whose samples the writers hold now.
  std::size_t groups() const {
    std::lock_guard lock(mutex_);
    std::set<std::string> all(current_.groups);
    all.insert(previous_.groups.begin(), previous_.groups.end());
    return all.size();
  }
  int rotations() const {
    std::lock_guard lock(mutex_);
    return rotations_;
  }

 private:
  struct Generation {
    std::unique_ptr<Writer<T>> writer;
    std::set<std::string> groups;   // whose samples it holds
    std::set<std::string> written;  // those written to it (not copied into it)
    std::map<std::string, T> last;  // instance -> its last sample here
  };

  void rotate() {
    Generation next;
    next.writer = bus_.writer<T>();
    std::set<std::string> spanning;  // written now, with instances in the generation deleted
    for (const auto& g : current_.written) {
      if (previous_.groups.count(g)) spanning.insert(g);
    }
    for (const Generation* from : {&previous_, &current_}) {  // the newer sample of an instance wins
      for (const auto& [key, s] : from->last) {
        if (spanning.count(group_(s))) next.last[key] = s;
      }
    }
    for (const auto& [key, s] : next.last) next.writer->write(s);
    next.groups = spanning;
    previous_ = std::move(current_);  // the old previous generation is deleted here
    current_ = std::move(next);
    ++rotations_;
  }

  Bus& bus_;
  const std::size_t per_generation_;
  std::function<std::string(const T&)> group_;
  mutable std::mutex mutex_;
  Generation current_, previous_;
  int rotations_ = 0;
};

// A reader of a keyed, transient-local topic that is made again once it has seen 2 x `keep`
// groups (runs; the history a new reader gets holds up to `keep` of them): Fast DDS 2.9
// readers keep every instance they ever saw, also after its writers are gone (measured: about
// 340 B each); deleting the reader frees them. On Cyclone DDS it stays a plain reader: Cyclone
// frees a reader's instances when their writers go, and re-made readers made its memory grow
// instead (measured: a soak client 16.6 -> 22.7 MB over 1,000 runs, against flat).
// The new reader is made first and the old one deleted once the new one is matched with as
// many writers: in between, both deliver, so handlers see repeats (which parex's handlers
// take as they come: states only move forward), never a gap. A new reader not matched within
// `overlap` is dropped and the old one kept (tried again later). Runs count only once the new
// reader's history has arrived, and rotations are at least `min_interval` apart.
template <class T>
class RotatingReader final : public Reader<T> {
 public:
  RotatingReader(Bus& bus, std::size_t keep, std::function<std::string(const T&)> group, ReaderHandlers<T> handlers,
                 std::chrono::milliseconds overlap = std::chrono::milliseconds(3000),
                 std::chrono::milliseconds min_interval = std::chrono::milliseconds(5000))
      : bus_(bus), keep_(keep < 1 ? 1 : keep), group_(std::move(group)), user_(std::move(handlers)), overlap_(overlap),
        min_interval_(min_interval), rotates_(bus.vendor() == Vendor::fastdds) {
    current_ = make();
    rotator_ = std::thread([this] { rotate_loop(); });
  }
  ~RotatingReader() override {
    {
      std::lock_guard lock(groups_mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    rotator_.join();
    std::unique_ptr<Reader<T>> r;
    {
      std::lock_guard lock(readers_mutex_);
      r = std::move(current_);
    }
  }
  int matched_writers() const override {
    std::lock_guard lock(readers_mutex_);
    return current_->matched_writers();
  }
  int rotations() const {
    std::lock_guard lock(readers_mutex_);
    return rotations_;
  }

 private:
  std::unique_ptr<Reader<T>> make() {
    ReaderHandlers<T> h;
    h.on_sample = [this](const T& sample) {
      note(group_(sample));
      if (user_.on_sample) user_.on_sample(sample);
    };
    h.on_writer_lost = user_.on_writer_lost;
    h.skip_own = user_.skip_own;
    return bus_.reader<T>(std::move(h));
  }
  // On a vendor thread, which holds the vendor reader's lock: only groups_mutex_ is taken
  // here, and nobody calls into the vendor while holding it.
  void note(const std::string& g) {
    if (!rotates_) return;
    std::lock_guard lock(groups_mutex_);
    if (seen_.insert(g).second && seen_.size() > 2 * keep_) {
      due_ = true;
      cv_.notify_all();
    }
  }
  void rotate_loop() {
    auto last = std::chrono::steady_clock::now();
    for (;;) {
      {
        std::unique_lock lock(groups_mutex_);
        cv_.wait(lock, [&] { return stop_ || due_; });
        if (stop_) return;
        // Not more often than min_interval (stop still ends the wait).
        if (cv_.wait_until(lock, last + min_interval_, [&] { return stop_; })) return;
        due_ = false;
      }
      last = std::chrono::steady_clock::now();
      // Only this thread replaces current_: reading it here needs no lock.
      const int writers = current_->matched_writers();
      auto fresh = make();  // its transient-local history arrives as it matches
      const auto until = std::chrono::steady_clock::now() + overlap_;
      while (fresh->matched_writers() < writers && std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      std::unique_ptr<Reader<T>> old;
      if (fresh->matched_writers() < writers) {
        old = std::move(fresh);  // not matched in time (discovery slow or down): keep the old one
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));  // its history delivered
        std::lock_guard lock(readers_mutex_);
        old = std::move(current_);
        current_ = std::move(fresh);
        ++rotations_;
      }
      {
        std::lock_guard lock(groups_mutex_);
        seen_.clear();  // the history the new reader brought does not count
      }
      old.reset();  // waits for its callbacks in progress: no lock of ours held
    }
  }

  Bus& bus_;
  const std::size_t keep_;
  std::function<std::string(const T&)> group_;
  ReaderHandlers<T> user_;
  const std::chrono::milliseconds overlap_, min_interval_;
  const bool rotates_;
  std::mutex groups_mutex_;  // seen_, due_, stop_
  std::condition_variable cv_;
  std::set<std::string> seen_;
  bool due_ = false, stop_ = false;
  mutable std::mutex readers_mutex_;  // current_, rotations_
  std::unique_ptr<Reader<T>> current_;
  int rotations_ = 0;
  std::thread rotator_;
};

}  // namespace parex::bus
