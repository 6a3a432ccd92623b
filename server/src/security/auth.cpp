// Bearer tokens checked against a table of SHA-256 hashes (see auth.h).
#include "rescueplan/server/security/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <fstream>
#include <sstream>

#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {
namespace {

constexpr std::string_view kBearer = "Bearer ";

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool ParseDigest(std::string_view hex, Authenticator::Digest* out) {
  if (hex.size() != 64) return false;
  for (std::size_t i = 0; i < 32; ++i) {
    const int hi = HexValue(hex[2 * i]), lo = HexValue(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    (*out)[i] = std::uint8_t(hi * 16 + lo);
  }
  return true;
}

bool ValidTenant(std::string_view t) {
  if (t.empty() || t.size() > 64) return false;
  for (char c : t)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
          c == '_' || c == '-'))
      return false;
  return true;
}

// Splits a line on spaces and tabs.
std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace

Authenticator::Digest Authenticator::Sha256(std::string_view text) {
  Digest d{};
  unsigned int len = 0;
  EVP_Digest(text.data(), text.size(), d.data(), &len, EVP_sha256(), nullptr);
  return d;
}

Result<Authenticator> Authenticator::FromFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return Status::InvalidArgument("--auth-tokens-file: cannot read " + api::Quoted(path, 200));
  std::stringstream text;
  text << in.rdbuf();
  return FromText(text.str(), path);
}

Result<Authenticator> Authenticator::FromText(std::string_view text, const std::string& source) {
  Authenticator auth;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::vector<std::string_view> f = Fields(line);
    if (f.empty() || f[0][0] == '#') continue;
    auto bad = [&](const std::string& why) {
      return Status::InvalidArgument("--auth-tokens-file " + api::Quoted(source, 200) + " line " +
                                     std::to_string(line_no) + ": " + why +
                                     " (expected 'SHA256_HEX TENANT')");
    };
    if (f.size() != 2) return bad(std::to_string(f.size()) + " fields");
    Entry e;
    if (!ParseDigest(f[0], &e.digest)) return bad("the first field is not 64 hex digits");
    if (f[1] == "-")
      return bad(
          "tenant '-' looks like the file name column of sha256sum's output; write the "
          "tenant's name instead");
    if (!ValidTenant(f[1])) return bad("the tenant must be 1..64 characters of [A-Za-z0-9._-]");
    e.tenant = std::string(f[1]);
    for (const Entry& other : auth.entries_)
      if (other.digest == e.digest) return bad("this hash is listed twice");
    auth.entries_.push_back(std::move(e));
  }
  if (auth.entries_.empty())
    return Status::InvalidArgument("--auth-tokens-file " + api::Quoted(source, 200) +
                                   " lists no token (every call would be refused)");
  return auth;
}

Result<std::string> Authenticator::Authenticate(
    const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) const {
  if (!enabled()) return std::string();
  auto [first, last] = metadata.equal_range("authorization");
  if (first == last) return AuthenticateHeader(nullptr);
  if (std::next(first) != last)
    return Status::Unauthenticated("the call carries more than one 'authorization' metadata entry");
  const std::string_view value(first->second.data(), first->second.size());
  return AuthenticateHeader(&value);
}

Result<std::string> Authenticator::AuthenticateHeader(const std::string_view* header) const {
  if (!enabled()) return std::string();
  if (header == nullptr)
    return Status::Unauthenticated(
        "missing credentials: the call has no 'authorization' metadata; send "
        "'authorization: Bearer <token>' (client: --token or RESCUEPLAN_TOKEN)");
  if (header->size() <= kBearer.size() || header->substr(0, kBearer.size()) != kBearer)
    return Status::Unauthenticated(
        "malformed credentials: the 'authorization' metadata must be 'Bearer <token>'");
  const Digest d = Sha256(header->substr(kBearer.size()));
  // Compare with every entry, in constant time each, so the time taken says nothing about which
  // hash (or how much of one) matched.
  const Entry* match = nullptr;
  for (const Entry& e : entries_)
    if (CRYPTO_memcmp(e.digest.data(), d.data(), d.size()) == 0) match = &e;
  if (match == nullptr)
    return Status::Unauthenticated(
        "invalid credentials: the bearer token is not known to this "
        "server");
  return match->tenant;
}

}  // namespace rescueplan::server
