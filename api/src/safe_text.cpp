// Bounded, escaped quoting of user strings, and the session id format (see safe_text.h).
#include "rescueplan/api/safe_text.h"

#include <sstream>

namespace rescueplan::api {

std::string FormatNumber(double value) {
  std::ostringstream os;
  os << value;
  return os.str();
}

std::string Quoted(std::string_view text, std::size_t max_bytes) {
  static const char kHex[] = "0123456789abcdef";
  std::string out = "'";
  const std::size_t n = text.size() < max_bytes ? text.size() : max_bytes;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    switch (c) {
      case '\n': out += "\\n"; continue;
      case '\r': out += "\\r"; continue;
      case '\t': out += "\\t"; continue;
      case '\'': out += "\\'"; continue;
      case '\\': out += "\\\\"; continue;
      default: break;
    }
    if (c < 0x20 || c >= 0x7f) {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += char(c);
    }
  }
  out += "'";
  if (text.size() > n) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

bool IsSessionId(std::string_view id) {
  if (id.size() != kSessionIdLength) return false;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

Status CheckSessionId(std::string_view id, std::string_view field) {
  if (id.empty()) return Status::InvalidArgument(std::string(field) + " is required");
  if (IsSessionId(id)) return Status::Ok();
  return Status::InvalidArgument(std::string(field) + " must be 32 lower-case hex digits, got " +
                                 Quoted(id));
}

}  // namespace rescueplan::api
