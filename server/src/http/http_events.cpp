// WatchSession as Server-Sent Events (see http_events.h).
#include "rescueplan/server/http/http_events.h"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

namespace rescueplan::server {
namespace {

// Events read from gRPC but not yet written to the HTTP client; a client slower than this is
// ended with RESOURCE_EXHAUSTED, as WatchSession ends a slow gRPC subscriber.
constexpr std::size_t kQueueBound = 256;

std::string ErrorEventText(const grpc::Status& status) {
  return "event: error\ndata: " + JsonErrorBody(status) + "\n\n";
}

class WatchStream final : public ApiEventStream {
 public:
  explicit WatchStream(CallGate* gate) : gate_(gate) {}

  // Starts the call (send_current forced on, so the first event, or the error, comes at once)
  // and reads its first event. Not OK: the call is over and the reply is that error.
  grpc::Status Open(pb::PlannerService::Stub* stub, const ApiRequest& in,
                    const pb::WatchSessionRequest& request) {
    if (grpc::Status s = ForwardAuthorization(in, &context_); !s.ok()) return s;
    if (!gate_->EnterStream(&context_)) {
      return gate_->closing()
                 ? grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down")
                 : grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                "too many open event streams (--http-max-event-streams); "
                                "close one and retry");
    }
    entered_ = true;
    pb::WatchSessionRequest forced = request;
    forced.set_send_current(true);
    reader_ = stub->WatchSession(&context_, forced);
    pb::SessionEvent first;
    if (!reader_->Read(&first)) return reader_->Finish();
    if (request.send_current()) queue_.push_back(std::move(first));
    thread_ = std::thread([this] { ReadLoop(); });
    return grpc::Status::OK;
  }

  ~WatchStream() override {
    context_.TryCancel();
    if (thread_.joinable()) thread_.join();
    if (entered_) gate_->Leave(&context_);
  }

  bool Next(std::chrono::milliseconds wait, std::string* chunk) override {
    std::unique_lock<std::mutex> lock(mu_);
    changed_.wait_for(lock, wait, [&] { return !queue_.empty() || done_; });
    if (!queue_.empty()) {
      *chunk = SessionEventText(queue_.front());
      queue_.pop_front();
      return true;
    }
    if (!done_) {
      *chunk = ": keep-alive\n\n";  // Also how a vanished client is found: the write fails.
      return true;
    }
    chunk->clear();
    if (!status_.ok()) {
      // The gateway's shutdown cancels the call: say why instead of "cancelled".
      const grpc::Status said =
          status_.error_code() == grpc::StatusCode::CANCELLED && gate_->closing()
              ? grpc::Status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down")
              : status_;
      *chunk = ErrorEventText(said);
      status_ = grpc::Status::OK;  // Sent once.
    }
    return false;
  }

 private:
  void ReadLoop() {
    pb::SessionEvent event;
    grpc::Status overflow;
    while (reader_->Read(&event)) {
      std::lock_guard<std::mutex> lock(mu_);
      if (queue_.size() >= kQueueBound) {
        overflow = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                                "the HTTP client reads events too slowly (more than " +
                                    std::to_string(kQueueBound) + " waiting)");
        context_.TryCancel();
        break;
      }
      queue_.push_back(event);
      changed_.notify_all();
    }
    grpc::Status status = reader_->Finish();
    std::lock_guard<std::mutex> lock(mu_);
    status_ = overflow.ok() ? status : overflow;
    done_ = true;
    changed_.notify_all();
  }

  CallGate* gate_;
  bool entered_ = false;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReader<pb::SessionEvent>> reader_;
  std::thread thread_;

  std::mutex mu_;
  std::condition_variable changed_;
  std::deque<pb::SessionEvent> queue_;
  bool done_ = false;
  grpc::Status status_;
};

}  // namespace

std::string SessionEventText(const pb::SessionEvent& event) {
  const char* kind = "unknown";
  switch (event.event_case()) {
    case pb::SessionEvent::kBeliefChanged: kind = "belief_changed"; break;
    case pb::SessionEvent::kPlan: kind = "plan"; break;
    case pb::SessionEvent::kEnded: kind = "ended"; break;
    default: break;
  }
  // ToJson prints no newline, so the event is one data line.
  return std::string("event: ") + kind + "\ndata: " + ToJson(event) + "\n\n";
}

StreamOpener WatchEvents(pb::PlannerService::Stub* stub, CallGate* gate) {
  return [stub, gate](const ApiRequest& in, std::shared_ptr<ApiEventStream>* out) -> ApiReply {
    pb::WatchSessionRequest request;
    if (grpc::Status s = BuildRequest(in, &request); !s.ok()) return ErrorReply(s);
    auto stream = std::make_shared<WatchStream>(gate);
    if (grpc::Status s = stream->Open(stub, in, request); !s.ok()) return ErrorReply(s);
    *out = std::move(stream);
    return {200, ""};
  };
}

}  // namespace rescueplan::server
