#include "async_sha256.h"

#include <algorithm>

#include "magcal/io/sha256.h"

namespace magcal::io::detail {

AsyncSha256::AsyncSha256(Sha256* sha) : sha_(sha) {}

AsyncSha256::~AsyncSha256() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void AsyncSha256::Add(std::string_view bytes) {
  if (bytes.empty()) return;
  std::unique_lock<std::mutex> lock(mutex_);
  if (queue_.empty() && bytes.size() < kInlineBytes && !error_) {
    // Nothing queued: the thread (if any) is idle, and only this producer adds.
    lock.unlock();
    try {
      sha_->Update(bytes);
    } catch (...) {
      lock.lock();
      error_ = std::current_exception();
      lock.unlock();
    }
    lock.lock();
    added_ += bytes.size();
    hashed_ += bytes.size();
    return;
  }
  queue_.push_back(bytes);
  added_ += bytes.size();
  if (!thread_.joinable()) {
    try {
      thread_ = std::thread([this] { Run(); });
    } catch (...) {  // no thread: the span is not queued (a wait for it would never return)
      queue_.pop_back();
      added_ -= bytes.size();
      throw;
    }
  }
  lock.unlock();
  changed_.notify_all();
}

std::uint64_t AsyncSha256::hashed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return hashed_;
}

void AsyncSha256::WaitFor(std::uint64_t end) {
  end = std::min(end, added_);  // bytes never given are never hashed
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return hashed_ >= end; });
  if (error_) std::rethrow_exception(error_);
}

void AsyncSha256::Drain() noexcept {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return queue_.empty(); });
}

void AsyncSha256::Run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopped, and everything queued is hashed
    const std::string_view bytes = queue_.front();
    const bool failed = error_ != nullptr;
    lock.unlock();
    std::exception_ptr error;
    if (!failed) {  // after a failure the digest is void: the rest is only released
      try {
        sha_->Update(bytes);
      } catch (...) {
        error = std::current_exception();
      }
    }
    lock.lock();
    if (error && !error_) error_ = error;
    queue_.pop_front();
    hashed_ += bytes.size();
    changed_.notify_all();
  }
}

}  // namespace magcal::io::detail
