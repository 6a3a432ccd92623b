// Session event hub and bounded subscriber queues (see session_events.h).
#include "rescueplan/server/rpc/session_events.h"

#include <chrono>

namespace rescueplan::server {

// --- QueuedSubscriber -------------------------------------------------------------------------

QueuedSubscriber::Offer QueuedSubscriber::Enqueue(EventPtr event) {
  std::lock_guard<std::mutex> lock(mu_);
  if (ending_ || finished_) return Offer::kRefused;
  if (queue_.size() >= bound_) {
    // Falling behind: drop what is queued and end (after the write in flight, if any).
    queue_.clear();
    ending_ = true;
    end_status_ = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                               "the subscriber fell behind: more than " + std::to_string(bound_) +
                                   " events were waiting (server flag --watch-queue-events); "
                                   "watch again to resume from the current state");
    return Offer::kOverflow;
  }
  queue_.push_back(std::move(event));
  return Offer::kQueued;
}

QueuedSubscriber::Action QueuedSubscriber::NextLocked() {
  if (finished_ || in_flight_) return Action::kNone;
  if (!queue_.empty()) {
    in_flight_ = std::move(queue_.front());
    queue_.pop_front();
    return Action::kWrite;
  }
  if (ending_) {
    finished_ = true;
    return Action::kFinish;
  }
  return Action::kNone;
}

void QueuedSubscriber::Pump() {
  Action action;
  EventPtr event;
  grpc::Status status;
  {
    std::lock_guard<std::mutex> lock(mu_);
    action = NextLocked();
    event = in_flight_;
    status = end_status_;
  }
  if (action == Action::kWrite) DoWrite(*event);
  else if (action == Action::kFinish) DoFinish(status);
}

void QueuedSubscriber::End(const grpc::Status& status, EventPtr last, bool drain) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (ending_ || finished_) return;
    ending_ = true;
    end_status_ = status;
    if (!drain) queue_.clear();
    if (drain && last) queue_.push_back(std::move(last));
  }
  Pump();
}

void QueuedSubscriber::WriteDone(bool ok) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_.reset();
    if (!ok && !finished_) {
      // The stream broke (client gone or cancelled): nothing more can be written.
      queue_.clear();
      if (!ending_) end_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "the stream broke");
      ending_ = true;
    }
  }
  Pump();
}

bool QueuedSubscriber::finished() const {
  std::lock_guard<std::mutex> lock(mu_);
  return finished_;
}

std::size_t QueuedSubscriber::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

// --- SessionEventHub --------------------------------------------------------------------------

bool SessionEventHub::Subscribe(const std::string& session,
                                std::shared_ptr<QueuedSubscriber> subscriber,
                                const pb::SessionEvent* current) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (shut_down_) return false;
    Topic& topic = topics_[session];
    if (current != nullptr) {
      pb::SessionEvent first = topic.last_belief ? *topic.last_belief : *current;
      first.set_session_id(session);
      first.set_sequence(topic.sequence);
      first.mutable_belief_changed()->set_reason(pb::BELIEF_CHANGE_REASON_CURRENT);
      first.mutable_belief_changed()->clear_robot();
      first.mutable_belief_changed()->set_changed_cells(0);
      subscriber->Enqueue(std::make_shared<const pb::SessionEvent>(std::move(first)));
    }
    topic.subscribers.push_back(subscriber);
  }
  subscriber->Pump();
  return true;
}

void SessionEventHub::Unsubscribe(const std::string& session, const QueuedSubscriber* subscriber) {
  std::shared_ptr<QueuedSubscriber> keep;  // Destroyed after the lock is released.
  std::lock_guard<std::mutex> lock(mu_);
  auto it = topics_.find(session);
  if (it == topics_.end()) return;
  auto& subs = it->second.subscribers;
  for (auto s = subs.begin(); s != subs.end(); ++s) {
    if (s->get() != subscriber) continue;
    keep = std::move(*s);
    subs.erase(s);
    break;
  }
}

std::uint64_t SessionEventHub::Publish(const std::string& session, pb::SessionEvent event) {
  std::vector<std::shared_ptr<QueuedSubscriber>> to_pump;
  std::uint64_t sequence = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = topics_.find(session);
    if (it == topics_.end()) return 0;  // Never watched (or closed): nobody to tell.
    Topic& topic = it->second;
    sequence = ++topic.sequence;
    event.set_session_id(session);
    event.set_sequence(sequence);
    event.set_unix_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count());
    auto shared = std::make_shared<const pb::SessionEvent>(std::move(event));
    if (shared->has_belief_changed()) topic.last_belief = shared;
    // Enqueued under the hub's lock, so every subscriber's queue is in sequence order.
    for (const auto& s : topic.subscribers) {
      if (s->Enqueue(shared) == QueuedSubscriber::Offer::kOverflow) ++overflows_;
      to_pump.push_back(s);  // Also an overflowed one: Pump starts its Finish.
    }
  }
  for (const auto& s : to_pump) s->Pump();
  return sequence;
}

void SessionEventHub::Close(const std::string& session, pb::WatchEndReason reason) {
  std::vector<std::shared_ptr<QueuedSubscriber>> subs;
  pb::SessionEvent last;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = topics_.find(session);
    if (it == topics_.end()) return;
    subs = std::move(it->second.subscribers);
    last.set_sequence(it->second.sequence + 1);
    topics_.erase(it);
  }
  last.set_session_id(session);
  last.set_unix_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count());
  last.mutable_ended()->set_reason(reason);
  auto shared = std::make_shared<const pb::SessionEvent>(std::move(last));
  for (const auto& s : subs) s->End(grpc::Status::OK, shared, /*drain=*/true);
}

void SessionEventHub::Shutdown() {
  std::vector<std::shared_ptr<QueuedSubscriber>> subs;
  {
    std::lock_guard<std::mutex> lock(mu_);
    shut_down_ = true;
    for (auto& [id, topic] : topics_)
      for (auto& s : topic.subscribers) subs.push_back(std::move(s));
    topics_.clear();
  }
  for (const auto& s : subs)
    s->End(grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down"), nullptr,
           /*drain=*/false);
}

void SessionEventHub::EndAll(const grpc::Status& status) {
  std::vector<std::shared_ptr<QueuedSubscriber>> subs;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [id, topic] : topics_)
      for (auto& s : topic.subscribers) subs.push_back(std::move(s));
    topics_.clear();
  }
  for (const auto& s : subs) s->End(status, nullptr, /*drain=*/false);
}

std::uint64_t SessionEventHub::overflows() const {
  std::lock_guard<std::mutex> lock(mu_);
  return overflows_;
}

std::size_t SessionEventHub::subscriber_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t n = 0;
  for (const auto& [id, topic] : topics_) n += topic.subscribers.size();
  return n;
}

}  // namespace rescueplan::server
