// Shared client pieces (see common.h).
#include "rescueplan/client/common.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include <grpcpp/support/client_interceptor.h>

#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/api/grpc_status.h"

namespace rescueplan::client {

Failure FromStatus(const Status& status) {
  return Failure{StatusCodeName(status.code()), status.message(), kExitFailure};
}

Failure FromGrpc(const grpc::Status& status) {
  return Failure{api::GrpcCodeName(status.error_code()), status.error_message(), kExitFailure};
}

Failure UsageFailure(std::string message) {
  return Failure{"INVALID_ARGUMENT", std::move(message), kExitUsage};
}

int ReportFailure(const std::string& command, const Failure& failure) {
  std::string message = failure.message;
  for (char& c : message)
    if (c == '\n' || c == '\r') c = ' ';
  std::cerr << "rescueplan " << command << ": " << failure.code << ": " << message << std::endl;
  return failure.exit_code;
}

std::string DefaultAddress() {
  const char* env = std::getenv("RESCUEPLAN_ADDRESS");
  if (env != nullptr && env[0] != '\0') return env;
  return "127.0.0.1:50051";
}

void AddAddressOption(CLI::App* sub, std::string* address) {
  sub->add_option("--address", *address,
                  "Server address host:port (default $RESCUEPLAN_ADDRESS or 127.0.0.1:50051)");
}

ConnectionOptions& Connection() {
  static ConnectionOptions options;
  return options;
}

void AddConnectionOptions(CLI::App* sub) {
  ConnectionOptions& o = Connection();
  sub->add_option("--token", o.token, "Bearer token sent on every call (default $RESCUEPLAN_TOKEN)")
      ->envname("RESCUEPLAN_TOKEN");
  sub->add_option("--tls-ca-file", o.tls_ca_file,
                  "PEM CA certificate of the server: speak TLS (default $RESCUEPLAN_TLS_CA_FILE)")
      ->envname("RESCUEPLAN_TLS_CA_FILE")
      ->check(CLI::ExistingFile);
  // Not RESCUEPLAN_TLS_CERT_FILE / _KEY_FILE: those are the server's own certificate, and a
  // container runs the health-check client with the server's environment.
  sub->add_option("--tls-cert-file", o.tls_cert_file,
                  "PEM client certificate for mutual TLS (default $RESCUEPLAN_CLIENT_CERT_FILE)")
      ->envname("RESCUEPLAN_CLIENT_CERT_FILE")
      ->check(CLI::ExistingFile);
  sub->add_option("--tls-key-file", o.tls_key_file,
                  "PEM key of --tls-cert-file (default $RESCUEPLAN_CLIENT_KEY_FILE)")
      ->envname("RESCUEPLAN_CLIENT_KEY_FILE")
      ->check(CLI::ExistingFile);
}

namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Adds `authorization: Bearer <token>` to every call of a channel: call credentials would do it
// only over TLS, and a loopback server with tokens is plaintext.
class TokenInterceptor final : public grpc::experimental::Interceptor {
 public:
  explicit TokenInterceptor(const std::string& header) : header_(header) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_INITIAL_METADATA))
      methods->GetSendInitialMetadata()->insert({"authorization", header_});
    methods->Proceed();
  }

 private:
  const std::string& header_;
};

class TokenInterceptorFactory final : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit TokenInterceptorFactory(std::string token) : header_("Bearer " + std::move(token)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new TokenInterceptor(header_);
  }

 private:
  const std::string header_;  // Outlives the interceptors: the channel owns this factory.
};

}  // namespace

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address) {
  grpc::ChannelArguments args;
  // Plan responses carry every path of every baseline; a 512 x 512 map needs more than gRPC's
  // 4 MiB default.
  args.SetMaxReceiveMessageSize(256 * 1024 * 1024);
  args.SetMaxSendMessageSize(64 * 1024 * 1024);
  const ConnectionOptions& o = Connection();
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!o.tls_ca_file.empty()) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = ReadFile(o.tls_ca_file);
    if (!o.tls_cert_file.empty()) ssl.pem_cert_chain = ReadFile(o.tls_cert_file);
    if (!o.tls_key_file.empty()) ssl.pem_private_key = ReadFile(o.tls_key_file);
    credentials = grpc::SslCredentials(ssl);
  }
  std::vector<std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>> interceptors;
  if (!o.token.empty()) interceptors.push_back(std::make_unique<TokenInterceptorFactory>(o.token));
  return grpc::experimental::CreateCustomChannelWithInterceptors(address, credentials, args,
                                                                 std::move(interceptors));
}

void SetTimeout(grpc::ClientContext* context, double seconds) {
  if (seconds <= 0) return;
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::microseconds(std::int64_t(seconds * 1e6)));
}

StopCheck StopAfterMs(std::int64_t budget_ms) {
  if (budget_ms <= 0) return NeverStop();
  return StopAtDeadline(std::chrono::steady_clock::now() + std::chrono::milliseconds(budget_ms));
}

void AddMapSourceOptions(CLI::App* sub, MapSourceOptions* o) {
  sub->add_option("--manifest", o->manifest,
                  "Manifest JSON listing the hypotheses, their weights and map files");
  sub->add_option("--map", o->maps,
                  "A hypothesis' map file (.map MovingAI, .yaml ROS map_server, .txt text rows); "
                  "repeat, one per hypothesis");
  sub->add_option("--weight", o->weights, "Weight of each --map, in order (repeat)");
  sub->add_option("--name", o->names, "Name of each --map, in order (optional, repeat)");
  sub->add_option("--fixed", o->fixed,
                  "With --map: a map file of fixed obstacles OR-ed into every hypothesis");
  sub->add_flag("--normalise", o->normalise, "Divide the weights by their sum");
  sub->add_option("--resolution", o->resolution,
                  "With --map: metres per cell (default: from ROS YAML maps, else 1.0)");
  sub->add_option("--label", o->label, "Session label (default: the manifest's)");
}

std::vector<std::string> NamesFromFiles(const std::vector<std::string>& files) {
  std::vector<std::string> names;
  for (const std::string& file : files) {
    const std::size_t slash = file.find_last_of('/');
    std::string stem = slash == std::string::npos ? file : file.substr(slash + 1);
    const std::size_t dot = stem.find_last_of('.');
    if (dot != std::string::npos && dot > 0) stem.resize(dot);
    if (stem.empty()) stem = "map" + std::to_string(names.size() + 1);
    names.push_back(stem);
  }
  // The same stem twice (a/map.map, b/map.map): number every copy, in order.
  for (std::size_t i = 0; i < names.size(); ++i) {
    int copies = 0;
    for (const std::string& n : names) copies += n == names[i] ? 1 : 0;
    if (copies < 2) continue;
    const std::string stem = names[i];
    int k = 0;
    for (std::string& n : names)
      if (n == stem) n = stem + "_" + std::to_string(++k);
  }
  return names;
}

bool HasMapSource(const MapSourceOptions& o) { return !o.manifest.empty() || !o.maps.empty(); }

Result<MapSource> LoadMapSource(const MapSourceOptions& o) {
  MapSource out;
  if (!o.manifest.empty()) {
    if (!o.maps.empty() || !o.weights.empty() || !o.names.empty())
      return Status::InvalidArgument("give either --manifest or --map/--weight/--name, not both");
    // The manifest says these itself; silently ignoring a flag would mislead.
    if (!o.fixed.empty())
      return Status::InvalidArgument(
          "--fixed is for --map files; put fixed_layer_file in the manifest");
    if (o.resolution != 0)
      return Status::InvalidArgument(
          "--resolution is for --map files; put resolution in the manifest");
    Result<LoadedManifest> m = LoadManifest(o.manifest);
    if (!m.ok()) return m.status();
    if (o.normalise) m->input.normalise_weights = true;
    out.label = o.label.empty() ? m->manifest.label() : o.label;
    out.input = std::move(m->input);
    out.queries = std::move(m->queries);
    return out;
  }
  if (o.maps.empty())
    return Status::InvalidArgument("no hypotheses: give --manifest FILE or --map FILE --weight W");
  if (o.weights.size() != o.maps.size())
    return Status::InvalidArgument(std::to_string(o.maps.size()) + " --map files but " +
                                   std::to_string(o.weights.size()) +
                                   " --weight values (give one weight per map)");
  if (!o.names.empty() && o.names.size() != o.maps.size())
    return Status::InvalidArgument(std::to_string(o.maps.size()) + " --map files but " +
                                   std::to_string(o.names.size()) + " --name values");
  rescueplan::v1::Manifest manifest;
  const std::vector<std::string> names = o.names.empty() ? NamesFromFiles(o.maps) : o.names;
  for (std::size_t i = 0; i < o.maps.size(); ++i) {
    auto* h = manifest.add_hypotheses();
    h->set_file(o.maps[i]);
    h->set_weight(o.weights[i]);
    h->set_name(names[i]);
  }
  manifest.set_fixed_layer_file(o.fixed);
  manifest.set_normalise_weights(o.normalise);
  if (o.resolution != 0) manifest.set_resolution(o.resolution);
  Result<MapSetInput> input = BuildMapSetInput(manifest, "", "--map");
  if (!input.ok()) return input.status();
  out.label = o.label;
  out.input = std::move(*input);
  return out;
}

std::string Fixed(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, value);
  return buf;
}

}  // namespace rescueplan::client
