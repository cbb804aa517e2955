#pragma once
/// @file live_feed.h
/// The hand-over of `vfkit serve --view`: the serve loop publishes each command it sends, the
/// page's server reads the latest at its own pace. publish() never waits: it copies into a
/// fixed buffer under try_lock and drops the update when the reader holds the lock (the next
/// cycle's will do), so the loop stays free of blocking and allocation.

#include <cstdint>
#include <mutex>

#include "vfkit/protocol.h"

namespace vfkit::view {

class LiveFeed {
 public:
  /// On the serve loop: real-time safe (no wait, no allocation).
  void publish(const protocol::Command& command) noexcept {
    if (!mutex_.try_lock()) return;
    latest_ = command;
    ++published_;
    mutex_.unlock();
  }
  /// On the reader's thread: copies the latest command into `out` and returns how many were
  /// published so far (0: none yet, `out` unchanged).
  std::uint64_t latest(protocol::Command& out) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (published_ > 0) out = latest_;
    return published_;
  }

 private:
  std::mutex mutex_;
  protocol::Command latest_;
  std::uint64_t published_ = 0;
};

}  // namespace vfkit::view
