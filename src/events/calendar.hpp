#pragma once
// Event calendar: the grains keyed by the time of their one pending event, as a calendar queue
// (time buckets; Brown 1988, Paul 2007). The keys of the current bucket sit in a small indexed
// binary heap; each later bucket of the year is an intrusive doubly linked list; keys beyond the
// year wait in an overflow list. When the heap runs empty the next non-empty bucket is poured
// into it, and when the year runs out (or the current bucket holds too many keys) the buckets are
// laid out afresh from the keys themselves. update() is O(1) on average, top() O(1).
//
// Buckets are chosen by floor((t - base) / width), which is monotone in t: every key in a later
// bucket is >= every key in an earlier one, so the heap's minimum is the calendar's minimum.
#include <cstdint>
#include <limits>
#include <vector>

#include "core/huge_pages.hpp"

namespace osc::events {

class Calendar {
 public:
  // All n grains, every key +infinity until updated.
  void reset(std::int32_t n);

  // A grain with the earliest key (any grain while every key is +infinity).
  std::int32_t top() const { return heap_.empty() ? 0 : heap_[0].grain; }
  double top_time() const { return heap_.empty() ? kInfinity : heap_[0].time; }
  double time_of(std::int32_t i) const { return entry_[i].time; }
  // The grain whose key is next after top()'s in the heap (grain -1 if the heap holds one key),
  // with the hint given with its key: most often the next event's grain, whose lines the engine
  // fetches while it takes the top event (the hint: its cell).
  struct Next {
    std::int32_t grain;
    std::uint32_t hint;
  };
  Next runner_up() const {
    const std::size_t n = heap_.size();
    if (n < 2) return {-1, 0};
    const Slot& s = n == 2 || heap_[1].time < heap_[2].time ? heap_[1] : heap_[2];
    return {s.grain, s.hint};
  }
  std::int32_t size() const { return static_cast<std::int32_t>(entry_.size()); }
  std::size_t memory_bytes() const {
    return entry_.capacity() * sizeof(Entry) + head_.capacity() * sizeof(std::int32_t) +
           heap_.capacity() * sizeof(Slot);
  }

  // Grain i's key is t from now on; `hint` is kept with it (runner_up() returns it), unused here.
  void update(std::int32_t i, double t, std::uint32_t hint = 0);

 private:
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();
  // Where a grain's key is kept: nowhere (+infinity), the heap, or the list of bucket >= 0 (the
  // overflow list is bucket buckets_).
  static constexpr std::int32_t kNowhere = -1, kInHeap = -2;
  struct Entry {
    double time = kInfinity;
    std::int32_t where = kNowhere;
    std::int32_t next = -1;  // in a list: the next grain; in the heap: the heap position
    std::int32_t prev = -1;  // in a list: the previous grain (-1: the list's head)
    std::uint32_t hint = 0;  // (in what would be padding: 24 bytes either way)
  };
  struct Slot {
    double time;
    std::int32_t grain;
    std::uint32_t hint;      // (in what would be padding: 16 bytes either way)
  };
  static_assert(sizeof(Entry) == 24 && sizeof(Slot) == 16);

  std::int32_t bucket_of(double t) const;
  void place(std::int32_t i, double t, std::uint32_t hint);
  void unlink(std::int32_t i);
  void push_front(std::int32_t i, std::int32_t bucket);
  void heap_push(std::int32_t i);
  void heap_erase(std::int32_t k);
  void heap_fix(std::int32_t k);  // restore order around slot k after its key changed
  void sift_up(std::int32_t k);
  void sift_down(std::int32_t k);
  void heap_put(std::int32_t k, const Slot& s) {
    heap_[k] = s;
    entry_[s.grain].next = k;
  }
  void refill();   // after the heap ran empty: pour in the next bucket, or lay out a new year
  void lay_out();  // new base and width from every finite key, and every key in its bucket

  HugeVector<Entry> entry_;         // per grain
  HugeVector<std::int32_t> head_;   // first grain of each bucket's list; head_[buckets_]: overflow
  std::vector<Slot> heap_;          // the current bucket (and any key earlier than it)
  std::int32_t buckets_ = 1;        // buckets in a year
  std::int32_t current_ = 0;        // the bucket the heap holds
  double base_ = 0.0, width_ = 1.0, inv_width_ = 1.0;
  std::size_t max_heap_ = 64;       // lay out anew when the heap grows past this
};

}  // namespace osc::events
