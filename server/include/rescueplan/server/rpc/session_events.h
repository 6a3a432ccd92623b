// Session events for WatchSession: a small per-session hub that Observe, ResetBelief
// and map-set commits publish to, and the bounded per-subscriber queue that feeds one stream.
//
// Events of one session get consecutive sequence numbers (from 1, counted from the session's
// first subscription: events of a session nobody ever watched are dropped at once) in the order
// they are published, and every subscriber receives them in that order. A subscriber holds at most
// `bound` events not yet handed to gRPC (the one being written does not count); one more and it
// is ended with RESOURCE_EXHAUSTED, so a console that does not keep up never makes the server
// buffer without bound or slows the publishers (they never wait for a subscriber).
//
// Threading: gRPC calls (StartWrite, Finish) are never made while a hub or queue lock is held,
// because gRPC may run a reaction (OnWriteDone, OnDone) on the calling thread, and OnDone
// unsubscribes.
//
// Thread-safety: every public method of both classes is safe from any thread.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <grpcpp/support/status.h>

#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::server {

namespace pb = ::rescueplan::v1;

using EventPtr = std::shared_ptr<const pb::SessionEvent>;

// The bounded queue of one subscriber and its write state machine: at most one write in flight,
// Finish exactly once, never a write after Finish. The transport is the two hooks (a gRPC
// ServerWriteReactor in the service, a fake in tests).
class QueuedSubscriber {
 public:
  explicit QueuedSubscriber(std::size_t bound) : bound_(bound) {}
  virtual ~QueuedSubscriber() = default;
  QueuedSubscriber(const QueuedSubscriber&) = delete;
  QueuedSubscriber& operator=(const QueuedSubscriber&) = delete;

  enum class Offer {
    kQueued,    // Will be written.
    kOverflow,  // The queue was full: the subscriber now ends with RESOURCE_EXHAUSTED.
    kRefused,   // The subscriber is ending or ended already.
  };
  // A new event (the hub calls Enqueue under its lock, then Pump without it).
  Offer Enqueue(EventPtr event);
  // Starts the next write or the Finish if one is due (no lock held while calling the hooks).
  void Pump();
  // Ends the stream with `status`: with `drain`, the queued events and `last` (if any) are
  // written first (the queue bound does not apply to `last`); otherwise the queue is dropped.
  void End(const grpc::Status& status, EventPtr last, bool drain);
  // The transport finished the write in flight (ok = false: the stream broke).
  void WriteDone(bool ok);

  bool finished() const;       // Finish was called (or is being called).
  std::size_t queued() const;  // Events waiting (not counting the one in flight).

 protected:
  // Start writing `event` (it stays alive until WriteDone). Called without locks.
  virtual void DoWrite(const pb::SessionEvent& event) = 0;
  // Finish the stream. Called once, without locks, never with a write in flight.
  virtual void DoFinish(const grpc::Status& status) = 0;

 private:
  enum class Action { kNone, kWrite, kFinish };
  Action NextLocked();

  const std::size_t bound_;
  mutable std::mutex mu_;
  std::deque<EventPtr> queue_;
  EventPtr in_flight_;
  bool ending_ = false;    // No new events; finish once the queue is written.
  bool finished_ = false;  // Finish decided.
  grpc::Status end_status_;
};

class SessionEventHub {
 public:
  SessionEventHub() = default;
  SessionEventHub(const SessionEventHub&) = delete;
  SessionEventHub& operator=(const SessionEventHub&) = delete;

  // Adds a subscriber to `session`; false once Shutdown ran (the caller ends the stream with
  // UNAVAILABLE). With `current` (a BeliefChanged event of the session's state read before this
  // call), the subscriber's first event is the session's current belief, reason CURRENT, with the
  // sequence of the latest event published so far (0: none): the last published BeliefChanged
  // when there is one (it is newer than anything read before), else `current`. Any event
  // published later follows it.
  bool Subscribe(const std::string& session, std::shared_ptr<QueuedSubscriber> subscriber,
                 const pb::SessionEvent* current);
  // Removes it (no-op when already gone).
  void Unsubscribe(const std::string& session, const QueuedSubscriber* subscriber);
  // Stamps session_id, sequence and unix_ms, and hands the event to every subscriber of the
  // session. Returns the sequence given (0: the session was never watched, or is closed; the
  // event is dropped). Never blocks on a subscriber.
  std::uint64_t Publish(const std::string& session, pb::SessionEvent event);
  // The session is gone: every subscriber gets an `ended` event with `reason` after what it has
  // queued, then OK; the session's sequence is forgotten.
  void Close(const std::string& session, pb::WatchEndReason reason);
  // Ends every subscriber with UNAVAILABLE (queued events dropped) and refuses new ones.
  void Shutdown();
  // Ends every subscriber with `status` (queued events dropped) and forgets every session's
  // sequence; new subscribers are welcome (the replicas' event feed was interrupted).
  void EndAll(const grpc::Status& status);

  std::size_t subscriber_count() const;
  // Subscribers ended for falling behind, since the hub was made.
  std::uint64_t overflows() const;

 private:
  struct Topic {
    std::uint64_t sequence = 0;
    EventPtr last_belief;  // The latest BeliefChanged event published.
    std::vector<std::shared_ptr<QueuedSubscriber>> subscribers;
  };
  mutable std::mutex mu_;
  std::map<std::string, Topic> topics_;
  bool shut_down_ = false;
  std::uint64_t overflows_ = 0;
};

}  // namespace rescueplan::server
