// Transport security of rescueplan-server: the gRPC server credentials made from the --tls-*
// flags (plaintext when none is set). The PEM files are read and checked here, at start, so a
// missing file, a key that does not match its certificate or an unparsable CA bundle stops the
// server with a message naming the flag instead of a silent listen failure.
//
// Thread-safety: a pure function of the config and the files.
#pragma once

#include <memory>

#include <grpcpp/security/server_credentials.h>

#include "rescueplan/server/config.h"
#include "rescueplan/core/status.h"

namespace rescueplan::server {

// Insecure credentials when TLS is off; TLS (with client certificates required and verified
// against --tls-client-ca-file when that is set) otherwise. kInvalidArgument naming the flag.
Result<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const ServerConfig& config);

}  // namespace rescueplan::server
