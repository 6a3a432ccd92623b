// The UploadHypotheses reactor (see planner_service.h). It reads raw bytes and parses each
// message itself: gRPC's typed reader reports a message that fails to parse exactly like the end
// of the stream (OnReadDone(false)), which committed the hypotheses read so far. Here a parse
// failure fails the call and nothing is stored.
//
// Memory: the grids being assembled are charged to the server's budget message by message, before
// the message allocates them (and each message's own bytes while it is parsed), so a stream that
// would buffer past the free budget is refused at that message. The commit charges the rest of
// the new map set (the session's hypotheses copied in append mode, the masks) before building it.
#include <spdlog/spdlog.h>

#include <exception>
#include <optional>

#include "rescueplan/server/rpc/planner_service.h"
#include "rescueplan/api/grpc_status.h"
#include "rescueplan/api/memory_estimate.h"
#include "rescueplan/api/safe_text.h"
#include "rescueplan/api/upload_assembler.h"

namespace rescueplan::server {

// Reads the stream message by message into an api::UploadAssembler; at the end of the stream the
// commit (api::BuildUploadedMapSet inside SessionStore::Update) runs on a worker. On any error it
// finishes at once; the session is untouched because nothing was committed.
class PlannerService::UploadReactor final : public grpc::ServerReadReactor<grpc::ByteBuffer> {
 public:
  UploadReactor(PlannerService* service, grpc::CallbackServerContext* context,
                grpc::ByteBuffer* response)
      : service_(service),
        context_(context),
        response_(response),
        log_{"UploadHypotheses", "", SteadyClock::now()} {
    Result<std::string> tenant = service_->Authenticate(context);
    if (!tenant.ok()) {
      Fail(tenant.status());
      return;
    }
    log_.tenant = *tenant;
    StartRead(&buffer_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // The end of the stream, or the call broke (a parse failure cannot end up here).
      EndOfStream();
      return;
    }
    if (Status s = Consume(); !s.ok()) return Fail(s);
    StartRead(&buffer_);
  }

  void OnDone() override { delete this; }

 private:
  std::string MessageName() const {
    return "upload message " + std::to_string(messages_) + " (0-based)";
  }

  // Parses and adds the message in buffer_, charging what it brings first.
  Status Consume() {
    const std::int64_t message_bytes = std::int64_t(buffer_.Length());
    if (Status s = Charge(message_bytes, 0); !s.ok()) return s;
    pb::UploadHypothesesRequest message;
    grpc::Status parsed =
        grpc::SerializationTraits<pb::UploadHypothesesRequest>::Deserialize(&buffer_, &message);
    if (!parsed.ok())
      return Status::InvalidArgument(MessageName() + " is not a valid UploadHypothesesRequest (" +
                                     std::to_string(message_bytes) +
                                     " bytes that do not parse); nothing was stored");
    if (!upload_) {
      log_.session = message.session_id();
      Result<SessionSnapshot> snap = service_->RequireSession(log_.tenant, message.session_id());
      if (!snap.ok()) return snap.status();
      upload_.emplace(snap->id, snap->geometry, service_->config_.limits.max_hypotheses,
                      service_->config_.limits.max_memory_bytes);
    }
    const std::int64_t grid = upload_->GridBytesFor(message);
    if (Status s = Charge(message_bytes, grid); !s.ok()) return s;
    Status added = upload_->Add(message);
    grids_ += grid;
    ++messages_;
    if (Status s = Charge(0, 0); !s.ok()) return s;  // Shrinks: the message is parsed.
    return added;
  }

  // Sets the upload's charge to its grids plus `transient` bytes plus `more_grid` grid bytes
  // about to be allocated (kResourceExhausted at this message when they do not fit).
  Status Charge(std::int64_t transient, std::int64_t more_grid) {
    const std::string what = MessageName() + " of the upload to session " +
                             api::Quoted(log_.session.empty() ? "?" : log_.session);
    if (reservation_.bytes() == 0 && grids_ + transient + more_grid == 0) return Status::Ok();
    if (reservation_.bytes() == 0) {
      Result<Reservation> r = service_->budget_.Reserve(grids_ + transient + more_grid, what);
      if (!r.ok()) return r.status();
      reservation_ = std::move(r).value();
      return Status::Ok();
    }
    return reservation_.Resize(grids_ + transient + more_grid, what);
  }

  void EndOfStream() {
    if (context_->IsCancelled())
      return Fail(Status::Cancelled("the client cancelled the upload; the session is unchanged"));
    if (!upload_)
      return Fail(
          Status::InvalidArgument("the upload stream was empty (the first message must "
                                  "carry session_id)"));
    if (Status s = upload_->Finish(); !s.ok()) return Fail(s);
    if (!service_->pool_.TrySubmit([this] { GuardedCommit(); })) Fail(service_->Busy());
  }

  void GuardedCommit() {
    try {
      Commit();
    } catch (const std::exception& e) {
      Fail(Status::Internal(std::string("the server failed: ") + e.what()));
    } catch (...) {
      Fail(Status::Internal("the server failed"));
    }
  }

  void Commit() {
    const api::Limits& limits = service_->config_.limits;
    const int received = upload_->hypothesis_count();
    bool built = false;
    Result<SessionSnapshot> snap = service_->store_->Update(
        log_.tenant, log_.session,
        [&](const SessionSnapshot& current) -> Result<api::SessionChange> {
          // The first build moves the upload's grids into the map set, so it cannot run again
          // (a Redis store reruns `build` when another replica committed meanwhile).
          if (built)
            return Status::FailedPrecondition(
                "session " + api::Quoted(log_.session) +
                " was changed through another replica during this upload; nothing was stored, "
                "upload again");
          built = true;
          // The new map set beyond the grids already charged (they move into it).
          const int existing =
              upload_->mode() == pb::UPLOAD_MODE_APPEND && current.maps ? current.maps->size() : 0;
          const std::int64_t cells = std::int64_t(current.geometry.rows) * current.geometry.cols;
          if (Status s = api::CheckUploadedCount(*upload_, current, limits); !s.ok()) return s;
          Result<Reservation> build = service_->budget_.Reserve(
              std::max<std::int64_t>(
                  0, api::EstimateMapSetBytes(cells, existing + received) - received * cells),
              "the commit of the upload to session " + api::Quoted(log_.session));
          if (!build.ok()) return build.status();
          Result<MapSet> maps = api::BuildUploadedMapSet(*upload_, current, limits);
          if (!maps.ok()) return maps.status();
          // The store charges the finished map set itself when it stores it.
          reservation_.Release();
          api::SessionChange change = api::SessionChange::ReplaceMaps(
              std::make_shared<const MapSet>(std::move(maps).value()));
          change.on_commit = [this](const SessionSnapshot& c) { service_->OnMapSetCommitted(c); };
          return change;
        });
    if (!snap.ok()) return Fail(snap.status());
    pb::UploadHypothesesResponse response;
    api::FillSessionInfo(*snap, false, response.mutable_session());
    response.set_hypotheses_received(received);
    response.set_messages_received(upload_->messages());
    // Let go of the snapshot before answering: a client that deletes the session next must find
    // its map set's bytes back in the budget, not still held by this worker.
    snap = Status::Cancelled("released");
    bool own = false;
    grpc::Status serialized = grpc::SerializationTraits<pb::UploadHypothesesResponse>::Serialize(
        response, response_, &own);
    Done(serialized.ok() ? grpc::Status::OK : serialized);
  }

  void Fail(const Status& s) { Done(api::ToGrpcStatus(s)); }
  void Done(const grpc::Status& st) {
    reservation_.Release();
    LogRpc(log_.method, log_.tenant, log_.session, st, log_.start);
    Finish(st);  // OnDone (and delete) may follow at once: touch nothing after this.
  }

  PlannerService* service_;
  grpc::CallbackServerContext* context_;
  grpc::ByteBuffer* response_;
  CallLog log_;
  grpc::ByteBuffer buffer_;
  int messages_ = 0;
  std::int64_t grids_ = 0;  // Grid bytes the assembler holds (all charged).
  Reservation reservation_;
  std::optional<api::UploadAssembler> upload_;
};

grpc::ServerReadReactor<grpc::ByteBuffer>* PlannerService::UploadHypotheses(
    grpc::CallbackServerContext* context, grpc::ByteBuffer* response) {
  return new UploadReactor(this, context, response);
}

}  // namespace rescueplan::server
