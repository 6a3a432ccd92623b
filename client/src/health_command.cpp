// `rescueplan health`: asks the standard grpc.health.v1.Health/Check and exits 0 on SERVING.
//
// Debian's gRPC ships no generated health stubs, so the call goes through grpc::GenericStub with
// the two tiny messages encoded by hand: HealthCheckRequest { string service = 1; } and
// HealthCheckResponse { ServingStatus status = 1; } (UNKNOWN 0, SERVING 1, NOT_SERVING 2,
// SERVICE_UNKNOWN 3).
#include <future>
#include <iostream>

#include <grpcpp/generic/generic_stub.h>

#include "rescueplan/client/commands.h"
#include "rescueplan/client/common.h"

namespace rescueplan::client {
namespace {

std::string EncodeRequest(const std::string& service) {
  std::string out;
  if (service.empty()) return out;  // proto3 leaves a default string out.
  out.push_back(char(0x0a));        // field 1, length-delimited
  std::size_t n = service.size();
  while (n >= 0x80) {
    out.push_back(char((n & 0x7f) | 0x80));
    n >>= 7;
  }
  out.push_back(char(n));
  return out + service;
}

// The status field of a HealthCheckResponse (0 when absent); -1 when the bytes are malformed.
int DecodeStatus(const std::string& bytes) {
  std::size_t i = 0;
  int status = 0;
  while (i < bytes.size()) {
    const unsigned tag = static_cast<unsigned char>(bytes[i++]);
    if ((tag & 7) != 0) return -1;  // Only varint fields are expected.
    std::uint64_t v = 0;
    int shift = 0;
    for (;;) {
      if (i >= bytes.size() || shift > 63) return -1;
      const unsigned b = static_cast<unsigned char>(bytes[i++]);
      v |= std::uint64_t(b & 0x7f) << shift;
      shift += 7;
      if ((b & 0x80) == 0) break;
    }
    if ((tag >> 3) == 1) status = int(v);
  }
  return status;
}

const char* ServingStatusName(int s) {
  switch (s) {
    case 0: return "UNKNOWN";
    case 1: return "SERVING";
    case 2: return "NOT_SERVING";
    case 3: return "SERVICE_UNKNOWN";
    default: return "UNRECOGNISED";
  }
}

struct HealthCommandOptions {
  std::string address = DefaultAddress();
  std::string service;
  double timeout = 2;
};

int RunHealth(const HealthCommandOptions& o) {
  grpc::GenericStub stub(MakeChannel(o.address));
  grpc::ClientContext context;
  SetTimeout(&context, o.timeout);
  const std::string request_bytes = EncodeRequest(o.service);
  grpc::Slice slice(request_bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request, &response,
                 [&done](grpc::Status s) { done.set_value(std::move(s)); });
  const grpc::Status s = done.get_future().get();
  if (!s.ok()) return ReportFailure("health", FromGrpc(s));
  std::vector<grpc::Slice> slices;
  std::string bytes;
  if (response.Dump(&slices).ok())
    for (const grpc::Slice& piece : slices)
      bytes.append(reinterpret_cast<const char*>(piece.begin()), piece.size());
  const int status = DecodeStatus(bytes);
  if (status != 1) {
    return ReportFailure("health", Failure{ServingStatusName(status),
                                           "server at " + o.address + " is not serving" +
                                               (o.service.empty() ? "" : " " + o.service)});
  }
  std::cout << "SERVING" << std::endl;
  return kExitOk;
}

}  // namespace

void AddHealthCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] =
      AddSubcommand(app, "health", RunHealth, exit_code,
                    "Exit 0 when the server answers SERVING to grpc.health.v1.Health/Check");
  AddAddressOption(sub, &o->address);
  sub->add_option("--service", o->service, "Service name to ask about (default: the server)");
  sub->add_option("--timeout", o->timeout, "Deadline of the check, seconds (default 2)");
}

}  // namespace rescueplan::client
