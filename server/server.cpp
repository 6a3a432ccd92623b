// Server assembly: listening port, message limits, health, reflection, the planner service.
#include "server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <spdlog/spdlog.h>

#include <cmath>

#include "grpc/health/v1/health.pb.h"
#include "store_factory.h"

namespace rescueplan::server {

Result<std::unique_ptr<PlannerServer>> PlannerServer::Start(const ServerConfig& config) {
  if (Status s = ValidateConfig(config); !s.ok()) return s;
  Result<StoreSpec> spec = ParseStoreSpec(config.store);
  if (!spec.ok()) return spec.status();
  Result<std::unique_ptr<SessionStore>> store =
      MakeSessionStore(*spec, config.limits, std::chrono::milliseconds(config.sweep_interval_ms));
  if (!store.ok()) return store.status();
  std::unique_ptr<PlannerServer> self(new PlannerServer());
  self->service_ = std::make_unique<PlannerService>(config, std::move(store).value());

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
  self->store_reachable_ = true;
  self->ProbeStore();
  PlannerServer* raw = self.get();
  self->probe_.Start(std::chrono::milliseconds(config.store_probe_interval_ms),
                     [raw] { raw->ProbeStore(); });
  return self;
}

void PlannerServer::ProbeStore() {
  const Status s = service_->store().Ping();
  const bool was = store_reachable_.exchange(s.ok());
  if (was == s.ok()) return;
  if (s.ok()) {
    spdlog::info("the session store is reachable again; health: SERVING");
  } else {
    spdlog::warn("{}; health: NOT_SERVING until it is back", s.message());
  }
  if (auto* health = server_->GetHealthCheckService()) health->SetServingStatus(s.ok());
}

PlannerServer::~PlannerServer() { Shutdown(std::chrono::milliseconds(0)); }

std::shared_ptr<grpc::Channel> PlannerServer::InProcessChannel() {
  return server_->InProcessChannel(grpc::ChannelArguments());
}

void PlannerServer::Shutdown(std::chrono::milliseconds grace) {
  if (shut_down_ || !server_) return;
  shut_down_ = true;
  probe_.Stop();
  if (auto* health = server_->GetHealthCheckService()) health->Shutdown();
  server_->Shutdown(std::chrono::system_clock::now() + grace);
  server_->Wait();
  service_->StopWorkers();
}

}  // namespace rescueplan::server
