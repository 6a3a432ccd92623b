// PlannerServer: builds and runs the gRPC server around PlannerService, with the standard
// grpc.health.v1.Health service (serving "" and "rescueplan.v1.PlannerService"; never behind the
// token check) and, unless --reflection=false, server reflection (so grpcurl and reflection
// clients work without the .proto). Plaintext or TLS (tls.h), tokens (auth.h), no port sharing.
// main() and the in-process tests use the same class.
//
// It opens the session store --store names. A background probe pings the store every
// --store-probe-interval-ms: while the store cannot be reached the health service reports
// NOT_SERVING (calls fail with UNAVAILABLE meanwhile), and SERVING again once it is back.
//
// Thread-safety: Start, Shutdown and Wait from one controlling thread; the server itself serves
// calls from gRPC's threads.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "rescueplan/server/config.h"
#include "rescueplan/server/rpc/planner_service.h"
#include "rescueplan/core/status.h"
#include "rescueplan/server/store/store_common.h"

namespace rescueplan::server {

class PlannerServer {
 public:
  // Validates the config, reads the tokens and TLS files (kInvalidArgument naming the flag, file
  // and line), opens the store, binds, starts serving. kFailedPrecondition when the address
  // cannot be bound (in use, bad host); the store's error when it cannot be opened (a Redis store
  // opens even while Redis is down: the server then starts NOT_SERVING).
  static Result<std::unique_ptr<PlannerServer>> Start(const ServerConfig& config);
  ~PlannerServer();  // Shuts down at once if Shutdown was not called.

  int port() const { return port_; }
  // "127.0.0.1:50051": the listen host with the bound port.
  const std::string& address() const { return address_; }
  // A channel to this server that skips the network (tests).
  std::shared_ptr<grpc::Channel> InProcessChannel();

  // Stops accepting calls, reports NOT_SERVING on the health service, lets in-flight calls run
  // for up to `grace` (then cancels them: their stop checks end the searches), waits for them and
  // stops the workers. Idempotent.
  void Shutdown(std::chrono::milliseconds grace);

  PlannerService& service() { return *service_; }
  grpc::Server& grpc_server() { return *server_; }

 private:
  PlannerServer() = default;
  void ProbeStore();
  std::unique_ptr<PlannerService> service_;
  PeriodicThread probe_;
  // Whether the last probe reached the store (ProbeStore alone reads and writes it: in Start,
  // then on the probe's thread).
  bool store_reachable_ = true;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string address_;
  bool shut_down_ = false;
};

}  // namespace rescueplan::server
