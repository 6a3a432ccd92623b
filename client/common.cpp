// Shared client pieces (see common.h).
#include "common.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "io/map_formats.h"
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

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address) {
  grpc::ChannelArguments args;
  // Plan responses carry every path of every baseline; a 512 x 512 map needs more than gRPC's
  // 4 MiB default.
  args.SetMaxReceiveMessageSize(256 * 1024 * 1024);
  args.SetMaxSendMessageSize(64 * 1024 * 1024);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

void SetTimeout(grpc::ClientContext* context, double seconds) {
  if (seconds <= 0) return;
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::microseconds(std::int64_t(seconds * 1e6)));
}

void AddMapSourceOptions(CLI::App* sub, MapSourceOptions* o) {
  sub->add_option("--manifest", o->manifest,
                  "Manifest JSON listing the hypotheses, their weights and map files");
  sub->add_option("--map", o->maps,
                  "A hypothesis' map file (.map MovingAI, .yaml ROS map_server, .txt text rows); "
                  "repeat, one per hypothesis");
  sub->add_option("--weight", o->weights, "Weight of each --map, in order (repeat)");
  sub->add_option("--name", o->names, "Name of each --map, in order (optional, repeat)");
  sub->add_option("--fixed", o->fixed, "With --map: a map file of fixed obstacles OR-ed into every hypothesis");
  sub->add_flag("--normalise", o->normalise, "Divide the weights by their sum");
  sub->add_option("--resolution", o->resolution,
                  "With --map: metres per cell (default: from ROS YAML maps, else 1.0)");
  sub->add_option("--label", o->label, "Session label (default: the manifest's)");
}

bool HasMapSource(const MapSourceOptions& o) { return !o.manifest.empty() || !o.maps.empty(); }

Result<MapSource> LoadMapSource(const MapSourceOptions& o) {
  MapSource out;
  if (!o.manifest.empty()) {
    if (!o.maps.empty() || !o.weights.empty() || !o.names.empty())
      return Status::InvalidArgument("give either --manifest or --map/--weight/--name, not both");
    // The manifest says these itself; silently ignoring a flag would mislead.
    if (!o.fixed.empty())
      return Status::InvalidArgument("--fixed is for --map files; put fixed_layer_file in the manifest");
    if (o.resolution != 0)
      return Status::InvalidArgument("--resolution is for --map files; put resolution in the manifest");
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
  for (std::size_t i = 0; i < o.maps.size(); ++i) {
    auto* h = manifest.add_hypotheses();
    h->set_file(o.maps[i]);
    h->set_weight(o.weights[i]);
    if (!o.names.empty()) h->set_name(o.names[i]);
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
