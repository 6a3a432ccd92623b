// HTTP/JSON <-> protobuf/gRPC conversions of the gateway's route handlers (see http_call.h).
#include "rescueplan/server/http/http_call.h"

#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "rescueplan/api/grpc_status.h"
#include "rescueplan/api/json.h"
#include "rescueplan/api/safe_text.h"

namespace rescueplan::server {
namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

grpc::Status Invalid(const std::string& message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
}

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// The index of the first non-space character at or after `i` (s.size() when none).
std::size_t SkipSpace(const std::string& s, std::size_t i) {
  while (i < s.size() && IsSpace(s[i])) ++i;
  return i;
}

bool IsBlank(const std::string& s) { return SkipSpace(s, 0) == s.size(); }

std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && IsSpace(s[b])) ++b;
  while (e > b && IsSpace(s[e - 1])) --e;
  return s.substr(b, e - b);
}

const FieldDescriptor* FindField(const Message& message, const std::string& name) {
  const auto* d = message.GetDescriptor();
  if (const FieldDescriptor* f = d->FindFieldByName(name)) return f;
  for (int i = 0; i < d->field_count(); ++i)
    if (d->field(i)->json_name() == name) return d->field(i);
  return nullptr;
}

// Whole-text integer / floating point parsing (no trailing characters, no overflow).
bool ParseSigned(const std::string& t, long long lo, long long hi, long long* out) {
  if (t.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(t.c_str(), &end, 10);
  if (end != t.c_str() + t.size() || errno == ERANGE || v < lo || v > hi) return false;
  *out = v;
  return true;
}
bool ParseUnsigned(const std::string& t, unsigned long long hi, unsigned long long* out) {
  if (t.empty() || t[0] == '-' || t[0] == '+') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
  if (end != t.c_str() + t.size() || errno == ERANGE || v > hi) return false;
  *out = v;
  return true;
}

// The request's path parameters (e.g. session_id) go into their fields; a body that names a
// different value is refused rather than silently overridden.
grpc::Status ApplyPathParams(const ApiRequest& in, Message* message) {
  for (const auto& [name, value] : in.path_params) {
    const FieldDescriptor* f = FindField(*message, name);
    if (f == nullptr || f->cpp_type() != FieldDescriptor::CPPTYPE_STRING || f->is_repeated())
      return grpc::Status(grpc::StatusCode::INTERNAL, "route parameter " + name +
                                                          " is not a string field of " +
                                                          message->GetDescriptor()->name());
    const auto* r = message->GetReflection();
    const std::string current = r->GetString(*message, f);
    if (!current.empty() && current != value)
      return Invalid(name + " in the request body differs from the one in the path");
    r->SetString(message, f, value);
  }
  return grpc::Status::OK;
}

}  // namespace

grpc::Status BuildRequest(const ApiRequest& in, Message* message) {
  const std::string type = message->GetDescriptor()->name();
  if (!IsBlank(in.body)) {
    grpc::Status s = FromJson(in.body, "the request body (" + type + " in JSON)", message);
    if (!s.ok()) return s;
  }
  for (const auto& [name, value] : in.query) {
    grpc::Status s = SetFieldFromText(name, value, "query parameter " + api::Quoted(name), message);
    if (!s.ok()) return s;
  }
  return ApplyPathParams(in, message);
}

grpc::Status ForwardAuthorization(const ApiRequest& in, grpc::ClientContext* context) {
  if (in.authorization.empty()) return grpc::Status::OK;
  for (char c : in.authorization)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return Invalid("the Authorization header holds a control character");
  context->AddMetadata("authorization", in.authorization);
  return grpc::Status::OK;
}

ApiReply ErrorReply(const grpc::Status& status) {
  return {HttpStatusFromGrpc(status.error_code()), JsonErrorBody(status)};
}

int HttpStatusFromGrpc(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED: return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 429;
    case grpc::StatusCode::CANCELLED: return 499;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 500;  // UNKNOWN, INTERNAL, DATA_LOSS.
  }
}

std::string JsonErrorBody(const grpc::Status& status) {
  return JsonErrorBody(HttpStatusFromGrpc(status.error_code()), status.error_code(),
                       status.error_message());
}

std::string JsonErrorBody(int http_status, grpc::StatusCode code, const std::string& message) {
  // Written by hand, not through protobuf's Struct printer: the keys keep this order, and the
  // message escapes only what JSON requires (no \u003c for '<').
  return "{\"error\":{\"code\":" + std::to_string(http_status) +
         ",\"status\":" + JsonString(api::GrpcCodeName(code)) +
         ",\"message\":" + JsonString(message) + "}}";
}

std::string JsonString(std::string_view text) {
  std::string out = "\"";
  out.reserve(text.size() + 2);
  static const char* kHex = "0123456789abcdef";
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      switch (c) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\r': out += "\\r"; break;
        case '\t': out += "\\t"; break;
        default:
          if (c < 0x20 || c == 0x7f) {
            out += "\\u00";
            out += kHex[c >> 4];
            out += kHex[c & 15];
          } else {
            out += char(c);
          }
      }
      ++i;
      continue;
    }
    // A well-formed UTF-8 sequence is copied; anything else becomes U+FFFD.
    const std::size_t len = c >= 0xf0 ? (c <= 0xf4 ? 4 : 0) : c >= 0xe0 ? 3 : c >= 0xc2 ? 2 : 0;
    bool ok = len > 0 && i + len <= text.size();
    for (std::size_t k = 1; ok && k < len; ++k)
      ok = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (ok && len == 3) {
      const unsigned char c1 = static_cast<unsigned char>(text[i + 1]);
      ok = !(c == 0xe0 && c1 < 0xa0) && !(c == 0xed && c1 >= 0xa0);  // Overlong, surrogate.
    } else if (ok && len == 4) {
      const unsigned char c1 = static_cast<unsigned char>(text[i + 1]);
      ok = !(c == 0xf0 && c1 < 0x90) && !(c == 0xf4 && c1 >= 0x90);  // Overlong, > U+10FFFF.
    }
    if (ok) {
      out.append(text.data() + i, len);
      i += len;
    } else {
      out += "\xef\xbf\xbd";
      ++i;
    }
  }
  out += '"';
  return out;
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string out;
  // Printing a valid message cannot fail (no Any with an unknown type in this API).
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

grpc::Status FromJson(const std::string& json, const std::string& what,
                      google::protobuf::Message* message) {
  const rescueplan::Status status = rescueplan::api::ParseJsonStrict(json, message);
  if (status.ok()) return grpc::Status::OK;
  return Invalid(what + " is not valid: " + status.message());
}

grpc::Status SetFieldFromText(const std::string& name, const std::string& text,
                              const std::string& what, google::protobuf::Message* message) {
  const FieldDescriptor* f = FindField(*message, name);
  const std::string type = message->GetDescriptor()->name();
  if (f == nullptr) return Invalid(what + ": " + type + " has no such field");
  if (f->is_repeated() || f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE)
    return Invalid(what + ": " + type + "." + f->name() + " is not a scalar field");
  const auto* r = message->GetReflection();
  auto bad = [&](const char* expected) {
    return Invalid(what + ": '" + text.substr(0, 40) + "' is not " + expected);
  };
  long long i = 0;
  unsigned long long u = 0;
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_BOOL:
      if (text == "true" || text == "1") r->SetBool(message, f, true);
      else if (text == "false" || text == "0") r->SetBool(message, f, false);
      else return bad("true or false");
      break;
    case FieldDescriptor::CPPTYPE_INT32:
      if (!ParseSigned(text, std::numeric_limits<std::int32_t>::min(),
                       std::numeric_limits<std::int32_t>::max(), &i))
        return bad("a 32-bit integer");
      r->SetInt32(message, f, std::int32_t(i));
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      if (!ParseSigned(text, std::numeric_limits<long long>::min(),
                       std::numeric_limits<long long>::max(), &i))
        return bad("a 64-bit integer");
      r->SetInt64(message, f, i);
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      if (!ParseUnsigned(text, std::numeric_limits<std::uint32_t>::max(), &u))
        return bad("an unsigned 32-bit integer");
      r->SetUInt32(message, f, std::uint32_t(u));
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      if (!ParseUnsigned(text, std::numeric_limits<unsigned long long>::max(), &u))
        return bad("an unsigned 64-bit integer");
      r->SetUInt64(message, f, u);
      break;
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT: {
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
        return bad("a finite number");
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) r->SetDouble(message, f, v);
      else r->SetFloat(message, f, float(v));
      break;
    }
    case FieldDescriptor::CPPTYPE_STRING: r->SetString(message, f, text); break;
    case FieldDescriptor::CPPTYPE_ENUM: {
      const auto* value = f->enum_type()->FindValueByName(text);
      if (value == nullptr) return bad(("a value of " + f->enum_type()->name()).c_str());
      r->SetEnum(message, f, value);
      break;
    }
    default: return Invalid(what + ": unsupported field type");
  }
  return grpc::Status::OK;
}

grpc::Status SplitJsonArray(const std::string& body, std::vector<std::string>* elements) {
  elements->clear();
  const auto no_close = [] {
    return Invalid("the request body is a JSON array without its closing ']'");
  };
  const auto text_after = [] { return Invalid("the request body has text after its JSON array"); };
  const auto end_of_array = [&](std::size_t close) {
    return SkipSpace(body, close + 1) == body.size() ? grpc::Status::OK : text_after();
  };
  std::size_t i = SkipSpace(body, 0);
  if (i == body.size()) return grpc::Status::OK;
  if (body[i] != '[') {
    elements->push_back(body);
    return grpc::Status::OK;
  }
  i = SkipSpace(body, i + 1);
  if (i == body.size()) return no_close();
  if (body[i] == ']') return end_of_array(i);  // [].
  std::size_t start = i;
  int depth = 0;
  bool in_string = false;
  for (; i < body.size(); ++i) {
    const char c = body[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '{' || c == '[') ++depth;
    else if ((c == '}' || c == ']') && depth > 0) --depth;
    else if (depth == 0 && (c == ',' || c == ']')) {
      std::string element = Trim(body.substr(start, i - start));
      if (element.empty())
        return Invalid("body element " + std::to_string(elements->size()) +
                       " (0-based) of the JSON array is empty");
      elements->push_back(std::move(element));
      if (c == ']') return end_of_array(i);
      start = i + 1;
    }
  }
  return no_close();
}

}  // namespace rescueplan::server
