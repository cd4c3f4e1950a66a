#include "events/calendar.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace osc::events {

namespace {
// Keys per bucket aimed at when the year is laid out: a heap of a few, few empty buckets.
constexpr double kKeysPerBucket = 2.0;
// Buckets per grain: the year spans about buckets / (keys per bucket) = 4 mean delays.
constexpr std::int32_t kBucketsPerGrain = 2;
// A current bucket holding more keys than this means the width is far too large: lay out anew
// (and, if the keys cannot be split, e.g. equal times, not again before the heap doubles).
constexpr std::size_t kMaxHeap = 16;
// Keys sampled for the median delay that sets the width.
constexpr std::int32_t kSample = 1024;
}  // namespace

void Calendar::reset(std::int32_t n) {
  entry_.assign(n, Entry{});
  buckets_ = std::max<std::int32_t>(1, kBucketsPerGrain * n);
  head_.assign(buckets_ + 1, -1);
  heap_.clear();
  current_ = 0;
  base_ = 0.0;
  width_ = inv_width_ = 1.0;
  max_heap_ = kMaxHeap;
}

std::int32_t Calendar::bucket_of(double t) const {
  const double x = (t - base_) * inv_width_;
  if (!(x >= 0.0)) return -1;  // before the year: joins the heap
  if (x >= static_cast<double>(buckets_)) return buckets_;
  return static_cast<std::int32_t>(x);
}

void Calendar::update(std::int32_t i, double t, std::uint32_t hint) {
  Entry& e = entry_[i];
  if (e.where == kInHeap && t < kInfinity && bucket_of(t) <= current_) {
    e.time = t;  // stays in the current bucket: move within the heap
    e.hint = hint;
    heap_[e.next].time = t;
    heap_[e.next].hint = hint;
    heap_fix(e.next);
    return;
  }
  if (e.where == kInHeap) heap_erase(e.next);
  else if (e.where >= 0) unlink(i);
  place(i, t, hint);
  if (heap_.empty()) refill();
  else if (heap_.size() > max_heap_) lay_out();
}

void Calendar::place(std::int32_t i, double t, std::uint32_t hint) {
  Entry& e = entry_[i];
  e.time = t;
  e.hint = hint;
  e.where = kNowhere;
  if (!(t < kInfinity)) return;
  const std::int32_t b = bucket_of(t);
  if (b <= current_) heap_push(i);
  else push_front(i, b);
}

void Calendar::push_front(std::int32_t i, std::int32_t bucket) {
  Entry& e = entry_[i];
  e.where = bucket;
  e.prev = -1;
  e.next = head_[bucket];
  if (e.next >= 0) entry_[e.next].prev = i;
  head_[bucket] = i;
}

void Calendar::unlink(std::int32_t i) {
  const Entry& e = entry_[i];
  if (e.prev >= 0) entry_[e.prev].next = e.next;
  else head_[e.where] = e.next;
  if (e.next >= 0) entry_[e.next].prev = e.prev;
}

void Calendar::refill() {
  // Pour the next non-empty bucket of the year into the heap.
  for (std::int32_t b = current_ + 1; b < buckets_; ++b) {
    if (head_[b] < 0) continue;
    current_ = b;
    for (std::int32_t i = head_[b]; i >= 0;) {
      const std::int32_t next = entry_[i].next;
      heap_push(i);
      i = next;
    }
    head_[b] = -1;
    return;
  }
  // The year is over: every remaining key is in the overflow list.
  current_ = buckets_;
  if (head_[buckets_] >= 0) lay_out();
}

void Calendar::lay_out() {
  // Every finite key, from the heap, the buckets and the overflow list.
  std::int32_t finite = 0;
  double earliest = kInfinity;
  for (const Entry& e : entry_)
    if (e.where != kNowhere) {
      ++finite;
      earliest = std::min(earliest, e.time);
    }
  heap_.clear();
  std::fill(head_.begin(), head_.end(), -1);
  current_ = 0;
  if (finite == 0) return;
  // Width: about kKeysPerBucket keys per bucket near the front. Delays from the earliest key
  // spread roughly exponentially, with a mean of median / ln 2 (the median, from a sample, is
  // not thrown off by a few keys far ahead). A degenerate spread (one key, all keys equal) keeps
  // the previous width.
  const std::int32_t stride = std::max<std::int32_t>(1, finite / kSample);
  std::vector<double> delays;
  delays.reserve(kSample + 1);
  for (std::int32_t i = 0, seen = 0; i < size(); ++i)
    if (entry_[i].where != kNowhere && seen++ % stride == 0) delays.push_back(entry_[i].time - earliest);
  auto middle = delays.begin() + static_cast<std::ptrdiff_t>(delays.size() / 2);
  std::nth_element(delays.begin(), middle, delays.end());
  const double width = kKeysPerBucket * (*middle / std::numbers::ln2) / finite;
  if (width > 1e-300 && std::isfinite(width)) {
    width_ = width;
    inv_width_ = 1.0 / width;
  }
  base_ = earliest;
  for (std::int32_t i = 0; i < size(); ++i)
    if (entry_[i].where != kNowhere) place(i, entry_[i].time, entry_[i].hint);
  // The earliest key is in bucket 0: the heap is not empty.
  max_heap_ = std::max(kMaxHeap, 2 * heap_.size());
}

void Calendar::heap_push(std::int32_t i) {
  entry_[i].where = kInHeap;
  heap_.push_back({entry_[i].time, i, entry_[i].hint});
  entry_[i].next = static_cast<std::int32_t>(heap_.size()) - 1;
  sift_up(static_cast<std::int32_t>(heap_.size()) - 1);
}

void Calendar::heap_erase(std::int32_t k) {
  const Slot last = heap_.back();
  heap_.pop_back();
  if (k == static_cast<std::int32_t>(heap_.size())) return;
  heap_put(k, last);
  heap_fix(k);
}

void Calendar::heap_fix(std::int32_t k) {
  if (k > 0 && heap_[k].time < heap_[(k - 1) >> 1].time) sift_up(k);
  else sift_down(k);
}

void Calendar::sift_up(std::int32_t k) {
  const Slot s = heap_[k];
  while (k > 0) {
    const std::int32_t parent = (k - 1) >> 1;
    if (!(s.time < heap_[parent].time)) break;
    heap_put(k, heap_[parent]);
    k = parent;
  }
  heap_put(k, s);
}

void Calendar::sift_down(std::int32_t k) {
  const std::int32_t n = static_cast<std::int32_t>(heap_.size());
  const Slot s = heap_[k];
  for (std::int32_t child = 2 * k + 1; child < n; child = 2 * k + 1) {
    if (child + 1 < n && heap_[child + 1].time < heap_[child].time) ++child;
    if (!(heap_[child].time < s.time)) break;
    heap_put(k, heap_[child]);
    k = child;
  }
  heap_put(k, s);
}

}  // namespace osc::events
