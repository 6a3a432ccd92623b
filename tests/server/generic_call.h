// Raw-bytes calls for the in-process service tests: a generic stub sends bytes that no generated
// stub would (an unparsable stream message, a protocol the test has no generated code for) and
// returns the raw answer. Every wait is bounded (20 s).
//
// Thread-safety: one call per function invocation, from one thread.
#pragma once

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace rescueplan::server::testing {

inline std::string ToBytes(const grpc::ByteBuffer& buffer) {
  std::vector<grpc::Slice> slices;
  std::string out;
  if (!buffer.Dump(&slices).ok()) return out;
  for (const auto& s : slices) out.append(reinterpret_cast<const char*>(s.begin()), s.size());
  return out;
}

inline grpc::ByteBuffer FromBytes(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

class CompletionWaiter {
 public:
  explicit CompletionWaiter(grpc::CompletionQueue* cq) : cq_(cq) {}
  // Waits (bounded) for the event `tag`; returns its ok flag, or false on a timeout.
  bool Wait(std::intptr_t tag) {
    void* got = nullptr;
    bool ok = false;
    const auto r =
        cq_->AsyncNext(&got, &ok, std::chrono::system_clock::now() + std::chrono::seconds(20));
    return r == grpc::CompletionQueue::GOT_EVENT && got == reinterpret_cast<void*>(tag) && ok;
  }

 private:
  grpc::CompletionQueue* cq_;
};

inline void Drain(grpc::CompletionQueue* cq) {
  cq->Shutdown();
  void* tag;
  bool ok;
  while (cq->Next(&tag, &ok)) {
  }
}

// A stream of raw messages to `method` (client streaming or bidi), then the call's status and
// its one response (empty when none came). Metadata pairs are added to the call.
inline grpc::Status RawStream(
    const std::shared_ptr<grpc::Channel>& channel, const std::string& method,
    const std::vector<std::string>& messages, std::string* response,
    const std::vector<std::pair<std::string, std::string>>& metadata = {}) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  for (const auto& [k, v] : metadata) ctx.AddMetadata(k, v);
  CompletionWaiter w(&cq);
  auto call = stub.PrepareCall(&ctx, method, &cq);
  call->StartCall(reinterpret_cast<void*>(1));
  bool open = w.Wait(1);
  std::intptr_t tag = 2;
  for (const std::string& m : messages) {
    if (!open) break;
    call->Write(FromBytes(m), reinterpret_cast<void*>(tag));
    open = w.Wait(tag++);  // False once the server finished the call early.
  }
  if (open) {
    call->WritesDone(reinterpret_cast<void*>(tag));
    w.Wait(tag++);
  }
  grpc::ByteBuffer out;
  call->Read(&out, reinterpret_cast<void*>(tag));
  const bool got = w.Wait(tag++);
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(tag));
  w.Wait(tag);
  Drain(&cq);
  if (response) *response = got ? ToBytes(out) : std::string();
  return status;
}

// One unary call by method name with raw request bytes.
inline grpc::Status RawUnary(const std::shared_ptr<grpc::Channel>& channel,
                             const std::string& method, const std::string& request,
                             std::string* response) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  auto call = stub.PrepareUnaryCall(&ctx, method, FromBytes(request), &cq);
  call->StartCall();
  grpc::ByteBuffer out;
  grpc::Status status;
  call->Finish(&out, &status, reinterpret_cast<void*>(1));
  CompletionWaiter(&cq).Wait(1);
  Drain(&cq);
  if (response) *response = ToBytes(out);
  return status;
}

}  // namespace rescueplan::server::testing
