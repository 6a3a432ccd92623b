// Server assembly: listening port, message limits, health, reflection, the planner service.
#include "server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <cmath>

#include "grpc/health/v1/health.pb.h"

namespace rescueplan::server {

Result<std::unique_ptr<PlannerServer>> PlannerServer::Start(const ServerConfig& config) {
  if (Status s = ValidateConfig(config); !s.ok()) return s;
  std::unique_ptr<PlannerServer> self(new PlannerServer());
  self->service_ = std::make_unique<PlannerService>(config);

  // Touch the health descriptor so the linker keeps health.pb.o (its static initialiser puts
  // grpc.health.v1 into the generated pool, where reflection finds it for grpcurl).
  (void)grpc::health::v1::HealthCheckResponse::descriptor();
  // Both are process-wide switches that must be set before the builder is made.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, grpc::InsecureServerCredentials(), &self->port_);
  builder.SetMaxReceiveMessageSize(config.max_message_bytes);
  builder.SetMaxSendMessageSize(config.max_message_bytes);
  builder.RegisterService(self->service_.get());
  self->server_ = builder.BuildAndStart();
  if (!self->server_ || self->port_ == 0)
    return Status::FailedPrecondition("could not listen on '" + config.listen +
                                      "' (address in use, or a bad host:port?)");
  const std::size_t colon = config.listen.rfind(':');
  self->address_ = config.listen.substr(0, colon) + ":" + std::to_string(self->port_);
  return self;
}

PlannerServer::~PlannerServer() { Shutdown(std::chrono::milliseconds(0)); }

std::shared_ptr<grpc::Channel> PlannerServer::InProcessChannel() {
  return server_->InProcessChannel(grpc::ChannelArguments());
}

void PlannerServer::Shutdown(std::chrono::milliseconds grace) {
  if (shut_down_ || !server_) return;
  shut_down_ = true;
  if (auto* health = server_->GetHealthCheckService()) health->Shutdown();
  service_->EndWatches();
  server_->Shutdown(std::chrono::system_clock::now() + grace);
  server_->Wait();
  service_->StopWorkers();
}

}  // namespace rescueplan::server
