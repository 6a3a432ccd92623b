// PlannerServer: builds and runs the gRPC server around PlannerService, with the standard
// grpc.health.v1.Health service (serving "" and "rescueplan.v1.PlannerService"; never behind the
// token check) and, unless --reflection=false, server reflection (so grpcurl and reflection
// clients work without the .proto). Plaintext or TLS (tls.h), tokens (auth.h), no port sharing.
// main() and the in-process tests use the same class.
//
// Thread-safety: Start, Shutdown and Wait from one controlling thread; the server itself serves
// calls from gRPC's threads.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "config.h"
#include "planner_service.h"
#include "rescueplan/core/status.h"

namespace rescueplan::server {

class PlannerServer {
 public:
  // Validates the config, reads the tokens and TLS files (kInvalidArgument naming the flag, file
  // and line), binds, starts serving. kFailedPrecondition when the address cannot be bound (in
  // use, bad host).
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
  std::unique_ptr<PlannerService> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string address_;
  bool shut_down_ = false;
};

}  // namespace rescueplan::server
