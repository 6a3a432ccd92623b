// Server assembly: listening port and credentials, message limits, health, reflection, the
// planner service and its token check.
#include "rescueplan/server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>

#include <spdlog/spdlog.h>

#include <cmath>

#include "grpc/health/v1/health.pb.h"
#include "rescueplan/api/safe_text.h"
#include "rescueplan/server/store/store_factory.h"
#include "rescueplan/server/security/tls.h"

namespace rescueplan::server {
namespace {

// Server reflection for one builder, on or off. Linking grpc++_reflection registers its plugin
// process-wide at static initialisation, for every builder; this option removes it from a
// builder when --reflection=false, and adds it when the static registration did not happen.
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool enabled) : enabled_(enabled) {}
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    grpc::reflection::ProtoServerReflectionPlugin probe;
    const std::string name = probe.name();
    bool present = false;
    for (auto it = plugins->begin(); it != plugins->end();) {
      if ((*it)->name() == name && (!enabled_ || present)) {
        it = plugins->erase(it);  // Off, or a second copy.
      } else {
        present = present || (*it)->name() == name;
        ++it;
      }
    }
    if (enabled_ && !present)
      plugins->push_back(std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>());
  }

 private:
  const bool enabled_;
};

Result<Authenticator> LoadAuthenticator(const ServerConfig& config) {
  if (config.auth_tokens_file.empty()) return Authenticator();
  return Authenticator::FromFile(config.auth_tokens_file);
}

}  // namespace

Result<std::unique_ptr<PlannerServer>> PlannerServer::Start(const ServerConfig& config) {
  if (Status s = ValidateConfig(config); !s.ok()) return s;
  Result<Authenticator> auth = LoadAuthenticator(config);
  if (!auth.ok()) return auth.status();
  Result<std::shared_ptr<grpc::ServerCredentials>> credentials = MakeServerCredentials(config);
  if (!credentials.ok()) return credentials.status();
  Result<StoreSpec> spec = ParseStoreSpec(config.store);
  if (!spec.ok()) return spec.status();
  // The store is made inside the service, which owns the memory budget the store charges.
  Status opened;
  StoreSettings settings;
  settings.quota.max_sessions = EffectiveMaxSessionsPerTenant(config);
  settings.quota.max_bytes = EffectiveMaxMemoryBytesPerTenant(config);
  settings.timeout_ms = int(config.store_timeout_ms);
  settings.sqlite_reserve_bytes = config.sqlite_reserve_bytes;
  auto make_store = [&](MemoryBudget* budget) -> std::unique_ptr<SessionStore> {
    Result<std::unique_ptr<SessionStore>> store =
        MakeSessionStore(*spec, config.limits, std::chrono::milliseconds(config.sweep_interval_ms),
                         budget, settings);
    opened = store.status();
    return store.ok() ? std::move(store).value() : nullptr;
  };
  std::unique_ptr<PlannerServer> self(new PlannerServer());
  self->service_ = std::make_unique<PlannerService>(config, std::move(auth).value(), make_store);
  if (!opened.ok()) return opened;
  if (settings.quota.max_sessions > 0 || settings.quota.max_bytes > 0)
    spdlog::info("tenant quotas: max_sessions_per_tenant={} max_memory_bytes_per_tenant={}",
                 settings.quota.max_sessions, settings.quota.max_bytes);

  // Touch the health descriptor so the linker keeps health.pb.o (its static initialiser puts
  // grpc.health.v1 into the generated pool, where reflection finds it for grpcurl).
  (void)grpc::health::v1::HealthCheckResponse::descriptor();
  // A process-wide switch that must be set before the builder is made.
  grpc::EnableDefaultHealthCheckService(true);

  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, *credentials, &self->port_);
  // No port sharing: with SO_REUSEPORT a second server on a used port would silently take part
  // of the traffic (clients then miss sessions that exist). Without it, binding fails.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(config.max_message_bytes);
  builder.SetMaxSendMessageSize(config.max_message_bytes);
  builder.SetOption(std::make_unique<ReflectionOption>(config.reflection));
  builder.RegisterService(self->service_.get());
  self->server_ = builder.BuildAndStart();
  if (!self->server_ || self->port_ == 0)
    return Status::FailedPrecondition("could not listen on " + api::Quoted(config.listen, 200) +
                                      ": the address is in use (another server on this port?) "
                                      "or not a valid host:port of this machine");
  // Health answers for the whole server ("") and for the planning service by name.
  if (auto* health = self->server_->GetHealthCheckService())
    health->SetServingStatus(pb::PlannerService::service_full_name(), true);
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
  const bool was = store_reachable_;
  store_reachable_ = s.ok();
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
  service_->EndWatches();
  server_->Shutdown(std::chrono::system_clock::now() + grace);
  server_->Wait();
  service_->StopWorkers();
}

}  // namespace rescueplan::server
