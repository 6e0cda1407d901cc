#pragma once
// A SHA-256 fed on a thread of its own, so that the digest of a file trails its reading by a
// few blocks instead of holding up each one (internal to magcal_io).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <mutex>
#include <string_view>
#include <thread>

namespace magcal::io {
class Sha256;

namespace detail {

/// Hashes the spans it is given, in the order given, on a thread started at the first large
/// span. The caller keeps each span's bytes unchanged until the hash has passed them (WaitFor).
/// Invariant: hashed() <= added(); the digest is that of the spans' concatenation.
/// Thread-safety: one producer thread at a time (Add, WaitFor, added); hashed() from any.
class AsyncSha256 {
 public:
  /// `sha` is not owned and must outlive this object.
  explicit AsyncSha256(Sha256* sha);
  /// Hashes what is still queued (the spans must still be valid), then ends the thread.
  ~AsyncSha256();
  AsyncSha256(const AsyncSha256&) = delete;
  AsyncSha256& operator=(const AsyncSha256&) = delete;

  /// Queues `bytes` after the spans given before. A span shorter than `kInlineBytes` given while
  /// nothing is queued is hashed at once on the caller's thread (a thread's wake-up costs more).
  void Add(std::string_view bytes);
  /// Bytes given so far: the stream offset just past the last span.
  std::uint64_t added() const { return added_; }
  /// Bytes hashed so far.
  std::uint64_t hashed() const;
  /// Returns once the first `end` bytes given (at most added()) are hashed; rethrows a failure
  /// of the hash.
  void WaitFor(std::uint64_t end);
  /// WaitFor(added()).
  void WaitAll() { WaitFor(added_); }
  /// Waits for everything queued without throwing (for a destructor or an unwinding caller).
  void Drain() noexcept;

  static constexpr std::size_t kInlineBytes = std::size_t{1} << 20;

 private:
  void Run();

  Sha256* sha_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;  // a span queued, a span hashed, or stop
  std::deque<std::string_view> queue_;
  std::uint64_t added_ = 0;   // written by the producer only
  std::uint64_t hashed_ = 0;  // guarded by mutex_
  bool stop_ = false;         // guarded by mutex_
  std::exception_ptr error_;  // the first failure of Sha256::Update; guarded by mutex_
  std::thread thread_;
};

}  // namespace detail
}  // namespace magcal::io
