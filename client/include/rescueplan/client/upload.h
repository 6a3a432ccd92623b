// Uploading a map set to the server: CreateSession (unless a session id is given), then one
// UploadHypotheses stream carrying each hypothesis (and the fixed layer) in row chunks of about
// kUploadChunkBytes, with a progress bar on stderr when stderr is a terminal.
//
// Thread-safety: single-threaded use.
#pragma once

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "rescueplan/client/common.h"

namespace rescueplan::client {

// Bytes of cell data per stream message (64 KiB): far under gRPC's 4 MiB message limit, and
// small enough that the progress bar moves on 512 x 512 maps.
inline constexpr std::size_t kUploadChunkBytes = 1 << 16;

struct UploadSettings {
  std::string session_id;         // Empty: create a session.
  bool append = false;            // UPLOAD_MODE_APPEND instead of replace.
  std::uint32_t ttl_seconds = 0;  // For a new session; 0 = the server's default.
  double timeout_seconds = 60;
  bool progress = false;  // Draw a progress bar on stderr.
};

struct UploadResult {
  std::string session_id;
  int hypotheses = 0;
  int messages = 0;
  std::uint64_t generation = 0;
};

// Validates `source` locally first (so a bad weight never creates an empty session), then
// creates the session if needed and streams the hypotheses.
Outcome UploadMapSource(const std::shared_ptr<grpc::Channel>& channel, const MapSource& source,
                        const UploadSettings& settings, UploadResult* result);

// Registers `upload`.
void AddUploadCommand(CLI::App& app, int* exit_code);

}  // namespace rescueplan::client
