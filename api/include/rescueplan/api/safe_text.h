// safe_text: the one way a user-supplied string (a session id, a hypothesis or obstacle name, a
// page token, a header) enters a status message or a log line: quoted, cut to a few dozen bytes,
// and with every control, quote, backslash and non-ASCII byte escaped, so a 10 MiB id cannot
// make a 10 MiB message and a newline in a name cannot forge a log line. Also the session id
// format check.
//
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "rescueplan/core/status.h"

namespace rescueplan::api {

// Most bytes of a user string quoted in a message or a log line.
inline constexpr std::size_t kMaxQuotedBytes = 40;

// "'abc'" for "abc"; bytes < 0x20, 0x7f, >= 0x80, '\'' and '\\' escaped (\n, \r, \t, \', \\,
// \xHH); at most `max_bytes` input bytes, then "'... (N bytes)".
std::string Quoted(std::string_view text, std::size_t max_bytes = kMaxQuotedBytes);

// A number in a message, as `std::ostream <<` writes it ("0.5", "1e+308").
std::string FormatNumber(double value);

// Session ids are 32 lower-case hex digits (128 random bits).
inline constexpr std::size_t kSessionIdLength = 32;
bool IsSessionId(std::string_view id);
// kInvalidArgument naming `field` ("session_id", "page_token") unless `id` is a session id.
Status CheckSessionId(std::string_view id, std::string_view field);

}  // namespace rescueplan::api
