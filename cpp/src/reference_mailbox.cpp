#include "legstiff/reference_mailbox.hpp"

#include <utility>

namespace legstiff {

void ReferenceMailbox::publish(std::shared_ptr<const Reference> reference) {
  std::shared_ptr<const Reference> released;  // destroyed after the lock is dropped
  {
    std::lock_guard<std::mutex> lock(mutex_);
    released = std::exchange(pending_, std::move(reference));
    has_pending_.store(true, std::memory_order_release);
  }
}

const Reference* ReferenceMailbox::current() noexcept {
  if (has_pending_.load(std::memory_order_acquire) && mutex_.try_lock()) {
    // The old active reference goes to pending_, where the next publish() releases it.
    std::swap(active_, pending_);
    has_pending_.store(false, std::memory_order_relaxed);
    mutex_.unlock();
  }
  return active_.get();
}

}  // namespace legstiff
