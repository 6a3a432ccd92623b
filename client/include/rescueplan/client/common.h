// Pieces every subcommand of the `rescueplan` client shares: exit codes, the one-line failure
// report, the server address and channel, argument parsers for cells and points, and the map
// source options (a manifest, or --map/--weight pairs) used by upload and by --local runs.
//
// Thread-safety: free functions; the client is single-threaded.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <grpcpp/grpcpp.h>

#include "rescueplan/client/io/cell_args.h"
#include "rescueplan/client/io/manifest.h"
#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

namespace rescueplan::client {

// Exit codes of every subcommand.
inline constexpr int kExitOk = 0;        // Success.
inline constexpr int kExitFailure = 1;   // The request failed (gRPC error, bad file, no path).
inline constexpr int kExitUsage = 2;     // Bad command line.
inline constexpr int kExitMismatch = 3;  // scen: some length differs from the file's.

// Why a subcommand failed: printed as ONE line "rescueplan <cmd>: <CODE>: <message>".
struct Failure {
  std::string code;     // gRPC / core status name, e.g. "NOT_FOUND", "UNAVAILABLE".
  std::string message;  // What is wrong, naming the file, field, hypothesis or cell.
  int exit_code = kExitFailure;
};
// Empty when the step succeeded.
using Outcome = std::optional<Failure>;

Failure FromStatus(const Status& status);
Failure FromGrpc(const grpc::Status& status);
Failure UsageFailure(std::string message);
// Prints the failure as one line to stderr (newlines in the message become spaces) and returns
// its exit code.
int ReportFailure(const std::string& command, const Failure& failure);

// RESCUEPLAN_ADDRESS when set and non-empty, else 127.0.0.1:50051.
std::string DefaultAddress();
// --address host:port of the server (its help names DefaultAddress's fallbacks).
void AddAddressOption(CLI::App* sub, std::string* address);

// Adds the subcommand `name` with its options object (shared with the callback): when the
// subcommand is chosen, *exit_code becomes run(options).
template <class Options>
std::pair<CLI::App*, std::shared_ptr<Options>> AddSubcommand(CLI::App& app, const std::string& name,
                                                             int (*run)(const Options&),
                                                             int* exit_code,
                                                             const std::string& description) {
  auto options = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(name, description);
  sub->callback([options, run, exit_code] { *exit_code = run(*options); });
  return {sub, options};
}

// How every channel of this run reaches the server besides its address: a bearer token sent as
// `authorization: Bearer <token>` on every call, and TLS (on when tls_ca_file is set; a client
// certificate for mutual TLS when tls_cert_file / tls_key_file are set). One per process, set by
// the command line before any channel is made (the client is single-threaded).
struct ConnectionOptions {
  std::string token;          // --token, $RESCUEPLAN_TOKEN.
  std::string tls_ca_file;    // --tls-ca-file, $RESCUEPLAN_TLS_CA_FILE: PEM CA of the server.
  std::string tls_cert_file;  // --tls-cert-file, $RESCUEPLAN_CLIENT_CERT_FILE: PEM client cert.
  std::string tls_key_file;   // --tls-key-file, $RESCUEPLAN_CLIENT_KEY_FILE: its PEM key.
};
ConnectionOptions& Connection();
// Adds --token and the --tls-* options to `sub` (AddAllCommands does it for every subcommand
// with an --address).
void AddConnectionOptions(CLI::App* sub);
// A channel to `address` with Connection()'s token and TLS (plaintext without --tls-ca-file)
// that accepts large responses (paths of big maps).
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address);
// Sets the call deadline `seconds` from now (no deadline when seconds <= 0).
void SetTimeout(grpc::ClientContext* context, double seconds);

// One unary call of a remote RPC, e.g. CallRemote(*stub, &PlannerService::Stub::Plan, request,
// &response, timeout): the deadline is `timeout_seconds` from now (none when <= 0), the token
// and TLS are the channel's (MakeChannel), and a failed call is its gRPC status as a Failure.
template <typename Stub, typename Request, typename Response>
Outcome CallRemote(Stub& stub,
                   grpc::Status (Stub::*rpc)(grpc::ClientContext*, const Request&, Response*),
                   const Request& request, Response* response, double timeout_seconds) {
  grpc::ClientContext context;
  SetTimeout(&context, timeout_seconds);
  const grpc::Status status = (stub.*rpc)(&context, request, response);
  if (!status.ok()) return FromGrpc(status);
  return std::nullopt;
}

// The StopCheck of an in-process (--local) call with a time budget: `budget_ms` from now, or
// never when budget_ms <= 0.
StopCheck StopAfterMs(std::int64_t budget_ms);

// ParseCellArg, ParsePointArg: io/cell_args.h.

// Options naming the hypotheses to load: a manifest, or repeated --map FILE --weight W.
struct MapSourceOptions {
  std::string manifest;            // --manifest FILE.
  std::vector<std::string> maps;   // --map FILE (repeatable).
  std::vector<double> weights;     // --weight W (repeatable, one per --map).
  std::vector<std::string> names;  // --name NAME (optional, one per --map).
  std::string fixed;               // --fixed FILE: explicit fixed-obstacle layer.
  bool normalise = false;          // --normalise: divide the weights by their sum.
  double resolution = 0;           // --resolution M (0: from the maps, else 1.0).
  std::string label;               // --label TEXT for the session.
};
void AddMapSourceOptions(CLI::App* sub, MapSourceOptions* options);
// The hypothesis names of `--map` files without `--name`: each file's name without directory and
// extension ("scenarios/base/map2.map" -> "map2"); a name that repeats gets _1, _2, ... in order.
std::vector<std::string> NamesFromFiles(const std::vector<std::string>& files);
bool HasMapSource(const MapSourceOptions& options);

struct MapSource {
  std::string label;
  MapSetInput input;                        // As read (fixed layer not yet OR-ed in).
  std::vector<ManifestQueryInput> queries;  // From the manifest (empty for --map).
};
// Reads the manifest or the --map files (errors name the file and line).
Result<MapSource> LoadMapSource(const MapSourceOptions& options);

// Formats a number with `digits` decimals ("68.12").
std::string Fixed(double value, int digits);

}  // namespace rescueplan::client
