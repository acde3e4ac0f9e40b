// Hands a new Reference to a running control loop: publish() from any thread, current() from the loop's thread.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>

#include "legstiff/trajectory.hpp"

namespace legstiff {

class ReferenceMailbox {
 public:
  // Any thread; not real-time (it takes a lock). A reference the loop lets go of is released here, so the loop
  // never runs a destructor or a free.
  void publish(std::shared_ptr<const Reference> reference);
  // The loop's thread only. Never blocks, allocates or throws: while publish() holds the lock, the new reference
  // is taken on the next call instead.
  const Reference* current() noexcept;

 private:
  std::mutex mutex_;
  std::shared_ptr<const Reference> pending_;  // guarded by mutex_
  std::shared_ptr<const Reference> active_;   // owned by the loop's thread
  std::atomic<bool> has_pending_{false};
};

}  // namespace legstiff
