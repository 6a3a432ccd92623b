// Authenticator: who is calling. With a tokens file (--auth-tokens-file) every call of the
// planning service must carry the metadata `authorization: Bearer <token>`; the token's SHA-256
// is looked up in the file's table and names the caller's tenant. Without a tokens file every
// caller is the one anonymous tenant "" (the embedded default). The health service never asks.
//
// The check reads nothing but the call's metadata, so it works the same for every transport:
// plaintext loopback, TLS, and the HTTP gateway's in-process channel (which forwards the HTTP
// `authorization` header as this metadata). It is not a TLS-only AuthMetadataProcessor.
//
// Tokens file: one `SHA256_HEX TENANT` per line (64 hex digits, a space or tab, a tenant name of
// 1..64 characters from [A-Za-z0-9._-]); blank lines and lines starting with '#' are skipped.
// Only hashes are on disk. A bad line fails the load, naming the file and the line.
//
// Thread-safety: immutable after construction; Authenticate is safe from any thread.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/support/string_ref.h>

#include "rescueplan/core/status.h"

namespace rescueplan::server {

class Authenticator {
 public:
  using Digest = std::array<std::uint8_t, 32>;

  // No tokens: every caller is the anonymous tenant "".
  Authenticator() = default;
  // Reads a tokens file (kInvalidArgument "FILE line N: ..." for a bad line or an unreadable
  // file; a file without any token is refused too, since it would lock everybody out).
  static Result<Authenticator> FromFile(const std::string& path);
  // The same from text; `source` names it in errors.
  static Result<Authenticator> FromText(std::string_view text, const std::string& source);

  // True when calls need a token.
  bool enabled() const { return !entries_.empty(); }
  int token_count() const { return int(entries_.size()); }

  // The caller's tenant from its `authorization` metadata: kUnauthenticated saying whether the
  // metadata is missing, malformed or carries an unknown token (never echoing the token).
  Result<std::string> Authenticate(
      const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) const;
  // The same from the header's value, e.g. "Bearer s3cret" (nullptr: no header).
  Result<std::string> AuthenticateHeader(const std::string_view* authorization) const;

  // SHA-256 of `text` (OpenSSL).
  static Digest Sha256(std::string_view text);

 private:
  struct Entry {
    Digest digest;
    std::string tenant;
  };
  std::vector<Entry> entries_;
};

}  // namespace rescueplan::server
