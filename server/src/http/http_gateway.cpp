// The HTTP listener: the gate every request passes, route registration, console files, health,
// shutdown. Its connections (timeouts, keep-alive, lanes) are http_connections.h's.
#include "rescueplan/server/http/http_gateway.h"

#include <arpa/inet.h>
#include <httplib.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <condition_variable>
#include <future>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <thread>

#include <grpcpp/generic/generic_stub.h>

#include "rescueplan/server/http/console_assets.h"
#include "grpc/health/v1/health.pb.h"
#include "rescueplan/api/safe_text.h"
#include "rescueplan/server/http/http_api.h"
#include "rescueplan/server/http/http_connections.h"
#include "rescueplan/server/security/auth.h"

namespace rescueplan::server {

// Internal names in a namespace of their own (the server library is built in unity batches).
namespace http_gate {

// Nothing on the console page may come from elsewhere, and nothing may frame it.
constexpr const char* kContentSecurityPolicy =
    "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; script-src 'self'; "
    "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'";

// An event stream with nothing to say writes a comment this often (how a vanished client shows).
constexpr std::chrono::seconds kKeepAlive(10);

// What a curl user needs to send JSON.
constexpr const char* kSendJson =
    "send the header Content-Type: application/json (curl: --json, or -H 'Content-Type: "
    "application/json')";

// "/v1/sessions/{session_id}:plan" -> regex "/v1/sessions/([^/:]+):plan" and {"session_id"}.
std::string PatternToRegex(const std::string& pattern, std::vector<std::string>* names) {
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] == '{') {
      const std::size_t close = pattern.find('}', i);
      names->push_back(pattern.substr(i + 1, close - i - 1));
      out += "([^/:]+)";
      i = close;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

// host:port -> (host without IPv6 brackets, port); false when malformed.
bool SplitHostPort(const std::string& listen, std::string* host, int* port) {
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == listen.size()) return false;
  *host = listen.substr(0, colon);
  if (host->size() >= 2 && host->front() == '[' && host->back() == ']')
    *host = host->substr(1, host->size() - 2);
  const std::string p = listen.substr(colon + 1);
  if (p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos) return false;
  *port = std::stoi(p);
  return *port <= 65535;
}

std::string Lower(std::string s) {
  for (char& ch : s) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

std::string TrimText(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

bool IsIpLiteral(const std::string& host) {
  unsigned char buf[16];
  return ::inet_pton(AF_INET, host.c_str(), buf) == 1 ||
         ::inet_pton(AF_INET6, host.c_str(), buf) == 1;
}

bool IsWildcardHost(const std::string& host) {
  return host.empty() || host == "0.0.0.0" || host == "::" || host == "*";
}

// A Host header's or an origin's authority: the host in lower case without IPv6 brackets, and
// the port (-1: none given).
struct Authority {
  std::string host;
  int port = -1;
};

bool ValidHostName(const std::string& h) {
  if (h.empty() || h.size() > 253) return false;
  for (char ch : h)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '-' && ch != '_')
      return false;
  return true;
}

// "name", "name:8080", "10.0.0.5:8080", "[::1]:8080".
bool ParseAuthority(const std::string& text, Authority* out) {
  if (text.empty()) return false;
  std::string host, rest;
  if (text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string::npos) return false;
    host = text.substr(1, close - 1);
    rest = text.substr(close + 1);
    unsigned char buf[16];
    if (::inet_pton(AF_INET6, host.c_str(), buf) != 1) return false;
  } else {
    const std::size_t colon = text.find(':');
    if (colon != std::string::npos && text.find(':', colon + 1) != std::string::npos)
      return false;  // An IPv6 address without brackets.
    host = text.substr(0, colon);
    rest = colon == std::string::npos ? "" : text.substr(colon);
    if (!ValidHostName(host)) return false;
  }
  int port = -1;
  if (!rest.empty()) {
    if (rest[0] != ':' || rest.size() < 2 || rest.size() > 6 ||
        rest.find_first_not_of("0123456789", 1) != std::string::npos)
      return false;
    port = std::stoi(rest.substr(1));
    if (port > 65535) return false;
  }
  out->host = Lower(host);
  out->port = port;
  return true;
}

std::string HostText(const std::string& host) {
  return host.find(':') != std::string::npos ? "[" + host + "]" : host;
}

struct Origin {
  std::string scheme;  // "http" or "https".
  Authority authority;
};

int DefaultPort(const std::string& scheme) { return scheme == "https" ? 443 : 80; }

// "https://console.example:8443" (a browser's Origin header: no path, no user info).
bool ParseOrigin(const std::string& text, Origin* out) {
  const std::size_t sep = text.find("://");
  if (sep == std::string::npos) return false;
  out->scheme = Lower(text.substr(0, sep));
  if (out->scheme != "http" && out->scheme != "https") return false;
  return ParseAuthority(text.substr(sep + 3), &out->authority);
}

// The canonical text of an origin: lower case, the default port left out.
std::string OriginText(const Origin& o) {
  std::string out = o.scheme + "://" + HostText(o.authority.host);
  if (o.authority.port >= 0 && o.authority.port != DefaultPort(o.scheme))
    out += ":" + std::to_string(o.authority.port);
  return out;
}

// application/json, with an optional charset that must be UTF-8.
bool IsJsonType(const std::string& content_type) {
  const std::size_t semi = content_type.find(';');
  if (Lower(TrimText(content_type.substr(0, semi))) != "application/json") return false;
  if (semi == std::string::npos) return true;
  std::string params = Lower(content_type.substr(semi + 1));
  params.erase(std::remove(params.begin(), params.end(), ' '), params.end());
  const std::size_t charset = params.find("charset=");
  if (charset == std::string::npos) return true;
  std::string value = params.substr(charset + 8);
  value = value.substr(0, value.find(';'));
  value.erase(std::remove(value.begin(), value.end(), '"'), value.end());
  return value == "utf-8" || value == "utf8";
}

bool ChangesState(const std::string& method) {
  return method == "POST" || method == "PUT" || method == "PATCH" || method == "DELETE";
}

void SetError(httplib::Response& res, int http_status, grpc::StatusCode code,
              const std::string& message) {
  res.status = http_status;
  res.set_content(JsonErrorBody(http_status, code, message), "application/json");
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (char ch : text + ",") {
    if (ch == ',' || ch == ' ' || ch == '\t') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += ch;
    }
  }
  return out;
}

// A route as the gate sees it.
struct GateRoute {
  std::string method;
  std::regex regex;
  bool api = false;  // Needs a token (with tokens on).
};

struct HostEntry {
  std::string host;
  int port = -1;  // -1: any port.
};

}  // namespace http_gate

using http_gate::SetError;

struct HttpGateway::Impl final : CallGate {
  HttpGatewayOptions options;
  std::unique_ptr<HttpTransport> transport;
  httplib::Server* http = nullptr;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<pb::PlannerService::Stub> stub;
  std::vector<ApiRoute> routes;
  std::string capabilities;
  int port = 0;
  std::string address;
  bool tls = false;
  bool stopped = false;

  // The gate's tables (read-only once serving).
  Authenticator auth;
  bool tokens = false;
  bool wildcard_listen = false;
  std::vector<http_gate::HostEntry> hosts;
  std::set<std::string> origins;  // Canonical (OriginText).
  std::vector<http_gate::GateRoute> gate_routes;

  std::mutex mu;
  std::condition_variable idle;
  std::set<grpc::ClientContext*> active;   // Calls in flight on the in-process channel.
  std::set<grpc::ClientContext*> streams;  // Of those, the event streams (no end of their own).
  bool is_closing = false;

  bool Enter(grpc::ClientContext* context) override {
    std::lock_guard<std::mutex> lock(mu);
    if (is_closing) return false;
    active.insert(context);
    return true;
  }
  // Each open stream holds a thread of the stream lane: at most max_event_streams of them.
  bool EnterStream(grpc::ClientContext* context) override {
    std::lock_guard<std::mutex> lock(mu);
    if (is_closing || streams.size() >= MaxStreams()) return false;
    active.insert(context);
    streams.insert(context);
    return true;
  }
  void Leave(grpc::ClientContext* context) override {
    std::lock_guard<std::mutex> lock(mu);
    active.erase(context);
    streams.erase(context);
    if (active.empty()) idle.notify_all();
  }
  bool closing() override {
    std::lock_guard<std::mutex> lock(mu);
    return is_closing;
  }
  std::size_t MaxStreams() const { return std::size_t(std::max(1, options.max_event_streams)); }

  Status BuildGate(const std::string& listen_host);
  bool HostAllowed(const std::string& value) const;
  bool OriginAllowed(const std::string& value, const std::string& host) const;
  std::optional<std::string> AuthProblem(const httplib::Request& req) const;
  // The gate (http_gateway.h): true when it refused the request and wrote the answer into `res`.
  bool Refuse(const httplib::Request& req, httplib::Response& res) const;
  // Reads the body (none without Content-Length or Transfer-Encoding), at most max_body_bytes;
  // false when it could not, with the answer in `res`.
  bool ReadBody(const httplib::Request& req, const httplib::ContentReader& reader,
                std::string* body, httplib::Response& res) const;
  std::string TooLarge(std::uint64_t length) const;

  void RegisterGate();
  void RegisterApi();
  void RegisterConsole();
  void RegisterHealth();
  void RegisterErrors();
};

Status HttpGateway::Impl::BuildGate(const std::string& listen_host) {
  using http_gate::Lower;
  wildcard_listen = http_gate::IsWildcardHost(listen_host);
  if (!wildcard_listen) hosts.push_back({Lower(listen_host), -1});
  for (const char* loopback : {"localhost", "127.0.0.1", "::1"}) hosts.push_back({loopback, -1});
  for (const std::string& entry : options.allowed_hosts) {
    http_gate::Authority a;
    if (!http_gate::ParseAuthority(entry, &a))
      return Status::InvalidArgument("--http-allowed-hosts: " + api::Quoted(entry, 100) +
                                     " is not a host name, address or name:port");
    hosts.push_back({a.host, a.port});
  }
  for (const std::string& entry : options.allowed_origins) {
    http_gate::Origin o;
    if (!http_gate::ParseOrigin(entry, &o))
      return Status::InvalidArgument(
          "--http-allowed-origins: " + api::Quoted(entry, 100) +
          " is not an origin (scheme://host[:port], e.g. https://console.example:8443)");
    origins.insert(http_gate::OriginText(o));
  }
  if (!options.auth_tokens_file.empty()) {
    Result<Authenticator> loaded = Authenticator::FromFile(options.auth_tokens_file);
    if (!loaded.ok()) return loaded.status();
    auth = std::move(loaded).value();
    tokens = auth.enabled();
  }
  for (const ApiRoute& route : routes) {
    std::vector<std::string> names;
    gate_routes.push_back(
        {route.method, std::regex(http_gate::PatternToRegex(route.pattern, &names)), true});
  }
  for (const char* path : {"/v1/capabilities", "/healthz", "/", "/console/([A-Za-z0-9_.-]+)"})
    gate_routes.push_back({"GET", std::regex(path), false});
  return Status::Ok();
}

bool HttpGateway::Impl::HostAllowed(const std::string& value) const {
  http_gate::Authority a;
  if (!http_gate::ParseAuthority(value, &a)) return false;
  // Rebinding needs a name the attacker controls; every address of a wildcard listen is ours.
  if (wildcard_listen && http_gate::IsIpLiteral(a.host)) return true;
  const int effective_port = a.port >= 0 ? a.port : (tls ? 443 : 80);
  for (const http_gate::HostEntry& e : hosts)
    if (e.host == a.host && (e.port < 0 || e.port == effective_port)) return true;
  return false;
}

bool HttpGateway::Impl::OriginAllowed(const std::string& value, const std::string& host) const {
  http_gate::Origin o;
  if (!http_gate::ParseOrigin(value, &o)) return false;  // "null" (sandboxed, file:) included.
  if (origins.count(http_gate::OriginText(o)) > 0) return true;
  // Same origin: this server's scheme and the authority the request was sent to (its Host).
  http_gate::Authority h;
  if (o.scheme != (tls ? "https" : "http") || !http_gate::ParseAuthority(host, &h)) return false;
  const int default_port = http_gate::DefaultPort(o.scheme);
  return o.authority.host == h.host && (o.authority.port >= 0 ? o.authority.port : default_port) ==
                                           (h.port >= 0 ? h.port : default_port);
}

std::optional<std::string> HttpGateway::Impl::AuthProblem(const httplib::Request& req) const {
  const std::size_t count = req.get_header_value_count("Authorization");
  if (count == 0) return "missing credentials: send the header Authorization: Bearer <token>";
  if (count > 1)
    return "the request has more than one Authorization header: send one, Authorization: "
           "Bearer <token>";
  const std::string value = req.get_header_value("Authorization");
  for (char ch : value)
    if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f)
      return "malformed credentials: the Authorization header holds a control character";
  if (value.size() <= 7 || value.compare(0, 7, "Bearer ") != 0)
    return "malformed credentials: the Authorization header must be Bearer <token>";
  const std::string_view view(value);
  if (!auth.AuthenticateHeader(&view).ok())
    return "invalid credentials: the bearer token is not known to this server";
  return std::nullopt;
}

std::string HttpGateway::Impl::TooLarge(std::uint64_t length) const {
  const std::string limit = std::to_string(options.max_body_bytes);
  return (length > 0 ? "the request body is " + std::to_string(length) + " bytes, more than "
                     : std::string("the request body is larger than ")) +
         "this server takes (" + limit + " bytes, --max-message-bytes)";
}

bool HttpGateway::Impl::Refuse(const httplib::Request& req, httplib::Response& res) const {
  using grpc::StatusCode;
  HttpConnection* conn = HttpConnection::Current();
  const bool has_length = req.has_header("Content-Length");
  const bool chunked = req.has_header("Transfer-Encoding");
  const bool body_announced =
      chunked || (has_length && req.get_header_value("Content-Length") != "0");
  auto refuse = [&](int http_status, StatusCode code, const std::string& message) {
    SetError(res, http_status, code, message);
    // The body (if any) stays unread: the connection must not read it as the next request.
    if (body_announced && conn != nullptr) conn->CloseAfterResponse();
    return true;
  };
  // 1. Host (DNS rebinding).
  const std::size_t host_count = req.get_header_value_count("Host");
  const std::string host = req.get_header_value("Host");
  if (host_count > 1) return refuse(400, StatusCode::INVALID_ARGUMENT, "more than one Host header");
  if (host_count == 0 && req.version == "HTTP/1.1")
    return refuse(400, StatusCode::INVALID_ARGUMENT,
                  "the request has no Host header (HTTP/1.1 requires one)");
  if (host_count == 1 && !HostAllowed(host)) {
    http_gate::Authority a;
    const std::string name = http_gate::ParseAuthority(host, &a) ? a.host : host;
    return refuse(403, StatusCode::PERMISSION_DENIED,
                  "the Host header " + api::Quoted(host, 100) +
                      " is not a name of this server; to serve the API under that name, start "
                      "the server with --http-allowed-hosts " +
                      api::Quoted(name, 100));
  }
  // 2. Origin (cross-site requests) on what may change state.
  if (http_gate::ChangesState(req.method)) {
    const std::string own =
        std::string(tls ? "https://" : "http://") + (host.empty() ? address : host);
    if (req.has_header("Origin")) {
      const std::string origin = req.get_header_value("Origin");
      if (!OriginAllowed(origin, host))
        return refuse(403, StatusCode::PERMISSION_DENIED,
                      "cross-origin request refused: Origin " + api::Quoted(origin, 100) +
                          " is not this server's origin (" + api::Quoted(own, 100) +
                          "); to let pages from it call the API, start the server with "
                          "--http-allowed-origins " +
                          api::Quoted(origin, 100));
    } else {
      const std::string site = http_gate::Lower(req.get_header_value("Sec-Fetch-Site"));
      if (site == "cross-site" || site == "same-site")
        return refuse(403, StatusCode::PERMISSION_DENIED,
                      "cross-site request refused (Sec-Fetch-Site: " + api::Quoted(site) +
                          ", no Origin header)");
    }
  }
  // 3. The route.
  std::set<std::string> allowed;
  const http_gate::GateRoute* match = nullptr;
  for (const http_gate::GateRoute& r : gate_routes) {
    if (!std::regex_match(req.path, r.regex)) continue;
    allowed.insert(r.method);
    if (r.method == "GET") allowed.insert("HEAD");
    if (r.method == req.method || (r.method == "GET" && req.method == "HEAD")) match = &r;
  }
  const std::string path = req.path.substr(0, 80);  // JsonErrorBody escapes what it must.
  if (allowed.empty())
    return refuse(
        404, StatusCode::NOT_FOUND,
        "no route " + req.method + " " + path + " (GET /v1/capabilities lists the API's routes)");
  if (match == nullptr) {
    std::string list;
    for (const std::string& m : allowed) list += (list.empty() ? "" : ", ") + m;
    res.set_header("Allow", list);
    return refuse(405, StatusCode::UNIMPLEMENTED,
                  req.method + " is not allowed on " + path + "; it takes " + list);
  }
  // 4. The token, before anything of the body is read.
  if (match->api && tokens) {
    if (std::optional<std::string> problem = AuthProblem(req)) {
      res.set_header("WWW-Authenticate", "Bearer realm=\"rescueplan\"");
      return refuse(401, StatusCode::UNAUTHENTICATED, *problem);
    }
  }
  // 5. The body's framing and type.
  if (has_length && chunked)
    return refuse(400, StatusCode::INVALID_ARGUMENT,
                  "the request has both Content-Length and Transfer-Encoding");
  std::uint64_t length = 0;
  if (has_length) {
    const std::string text = req.get_header_value("Content-Length");
    if (req.get_header_value_count("Content-Length") > 1 || text.empty() || text.size() > 19 ||
        text.find_first_not_of("0123456789") != std::string::npos)
      return refuse(400, StatusCode::INVALID_ARGUMENT,
                    "Content-Length " + api::Quoted(text) + " is not one byte count");
    length = std::stoull(text);
  }
  if (chunked &&
      http_gate::Lower(http_gate::TrimText(req.get_header_value("Transfer-Encoding"))) != "chunked")
    return refuse(501, StatusCode::UNIMPLEMENTED,
                  "Transfer-Encoding " + api::Quoted(req.get_header_value("Transfer-Encoding")) +
                      " is not supported (only chunked)");
  if (!chunked && length == 0) return false;  // No body.
  if (!http_gate::ChangesState(req.method))
    return refuse(400, StatusCode::INVALID_ARGUMENT, req.method + " requests carry no body");
  const std::string encoding =
      http_gate::Lower(http_gate::TrimText(req.get_header_value("Content-Encoding")));
  if (!encoding.empty() && encoding != "identity")
    return refuse(
        415, StatusCode::INVALID_ARGUMENT,
        "the request body must not be compressed (Content-Encoding " + api::Quoted(encoding) + ")");
  const std::string type = req.get_header_value("Content-Type");
  if (!http_gate::IsJsonType(type))
    return refuse(415, StatusCode::INVALID_ARGUMENT,
                  (type.empty() ? std::string("the request body has no Content-Type")
                                : "the request body is " + api::Quoted(type, 80) + ", not JSON") +
                      ": " + http_gate::kSendJson);
  if (length > options.max_body_bytes)
    return refuse(413, StatusCode::RESOURCE_EXHAUSTED, TooLarge(length));
  return false;
}

bool HttpGateway::Impl::ReadBody(const httplib::Request& req, const httplib::ContentReader& reader,
                                 std::string* body, httplib::Response& res) const {
  if (!req.has_header("Content-Length") && !req.has_header("Transfer-Encoding")) return true;
  bool too_large = false;
  const bool ok = reader([&](const char* data, std::size_t size) {
    if (body->size() + size > options.max_body_bytes) {
      too_large = true;
      return false;
    }
    body->append(data, size);
    return true;
  });
  if (ok) return true;
  HttpConnection* conn = HttpConnection::Current();
  if (conn != nullptr) conn->CloseAfterResponse();
  if (too_large) SetError(res, 413, grpc::StatusCode::RESOURCE_EXHAUSTED, TooLarge(0));
  else if (conn != nullptr && conn->read_timed_out())
    SetError(res, 408, grpc::StatusCode::DEADLINE_EXCEEDED,
             "the request body stopped coming (a pause of " +
                 std::to_string(options.body_timeout.count()) +
                 " ms, --http-body-timeout-ms, or slower than " +
                 std::to_string(kMinBodyBytesPerSecond >> 10) + " KiB/s)");
  else
    SetError(res, 400, grpc::StatusCode::INVALID_ARGUMENT,
             "the request body ended before the length its headers announced");
  return false;
}

void HttpGateway::Impl::RegisterGate() {
  http->set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    return Refuse(req, res) ? httplib::Server::HandlerResponse::Handled
                            : httplib::Server::HandlerResponse::Unhandled;
  });
  // The same gate before the client sends its body (Expect: 100-continue), not after.
  http->set_expect_100_continue_handler(
      [this](const httplib::Request& req, httplib::Response& res) {
        return Refuse(req, res) ? res.status : 100;
      });
  // A connection that closes after this response says so, and promises no keep-alive.
  http->set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    HttpConnection* conn = HttpConnection::Current();
    if (conn != nullptr && conn->close_after_response() && !res.has_header("Connection"))
      res.set_header("Connection", "close");
    if (res.get_header_value("Connection") == "close") res.headers.erase("Keep-Alive");
  });
}

namespace http_gate {

// The events route: the error reply, or Server-Sent Events until the stream ends, the gateway
// shuts down (which cancels the call) or the client goes away (a failed write ends the provider;
// destroying the stream then cancels the call).
void ServeStream(const ApiRoute& route, const ApiRequest& in, httplib::Response& res) {
  std::shared_ptr<ApiEventStream> stream;
  ApiReply reply = route.open_stream(in, &stream);
  if (stream == nullptr) {
    res.status = reply.http_status;
    res.set_content(reply.json, "application/json");
    return;
  }
  res.set_header("Cache-Control", "no-cache");
  res.set_header("X-Accel-Buffering", "no");  // Proxies must not hold events back.
  res.set_chunked_content_provider("text/event-stream",
                                   [stream](std::size_t, httplib::DataSink& sink) {
                                     std::string chunk;
                                     const bool more = stream->Next(kKeepAlive, &chunk);
                                     if (!chunk.empty() && !sink.write(chunk.data(), chunk.size()))
                                       return false;
                                     if (!more) sink.done();
                                     return true;
                                   });
}

// Calls the route with the request (its body already read).
void Handle(const ApiRoute& route, const std::vector<std::string>& names,
            const httplib::Request& req, std::string body, httplib::Response& res) {
  ApiRequest in;
  in.body = std::move(body);
  // Query parameters from the URL only: httplib's req.params may also hold a form's fields.
  if (const std::size_t q = req.target.find('?'); q != std::string::npos) {
    httplib::Params query;
    httplib::detail::parse_query_text(req.target.substr(q + 1), query);
    for (const auto& [k, v] : query) in.query.emplace_back(k, v);
  }
  for (std::size_t i = 0; i < names.size() && i + 1 < req.matches.size(); ++i)
    in.path_params.emplace_back(names[i], req.matches[i + 1].str());
  in.authorization = req.get_header_value("Authorization");
  if (route.open_stream) {
    ServeStream(route, in, res);
    return;
  }
  ApiReply reply = route.handle(in);
  res.status = reply.http_status;
  res.set_content(reply.json, "application/json");
  if (reply.http_status == 401) res.set_header("WWW-Authenticate", "Bearer realm=\"rescueplan\"");
}

}  // namespace http_gate

void HttpGateway::Impl::RegisterApi() {
  for (const ApiRoute& route : routes) {
    std::vector<std::string> names;
    const std::string regex = http_gate::PatternToRegex(route.pattern, &names);
    if (route.method == "GET") {
      http->Get(regex, [&route, names](const httplib::Request& req, httplib::Response& res) {
        http_gate::Handle(route, names, req, "", res);
      });
      continue;
    }
    // Routes that may carry a body read it themselves, after the gate, with their own bound.
    httplib::Server::HandlerWithContentReader handler =
        [this, &route, names](const httplib::Request& req, httplib::Response& res,
                              const httplib::ContentReader& reader) {
          std::string body;
          if (!ReadBody(req, reader, &body, res)) return;
          http_gate::Handle(route, names, req, std::move(body), res);
        };
    if (route.method == "POST") http->Post(regex, handler);
    else if (route.method == "DELETE") http->Delete(regex, handler);
  }
  http->Get("/v1/capabilities", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(capabilities, "application/json");
  });
}

void HttpGateway::Impl::RegisterConsole() {
  auto serve = [](const std::string& path, httplib::Response& res) {
    const ConsoleAsset* asset = FindConsoleAsset(path);
    if (asset == nullptr) {
      SetError(res, 404, grpc::StatusCode::NOT_FOUND, "no console file " + api::Quoted(path, 80));
      return;
    }
    res.set_content(reinterpret_cast<const char*>(asset->data), asset->size, asset->content_type);
    res.set_header("Content-Security-Policy", http_gate::kContentSecurityPolicy);
    res.set_header("Cache-Control", "no-cache");
  };
  http->Get("/",
            [serve](const httplib::Request&, httplib::Response& res) { serve("index.html", res); });
  http->Get("/console/([A-Za-z0-9_.-]+)",
            [serve](const httplib::Request& req, httplib::Response& res) {
              serve(req.matches[1].str(), res);
            });
}

void HttpGateway::Impl::RegisterHealth() {
  // grpc.health.v1.Health/Check for the whole server (service ""), through the gate.
  http->Get("/healthz", [this](const httplib::Request&, httplib::Response& res) {
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(2));
    grpc::Status status(grpc::StatusCode::UNAVAILABLE, "the server is shutting down");
    if (Enter(&context)) {
      grpc::TemplatedGenericStub<grpc::health::v1::HealthCheckRequest,
                                 grpc::health::v1::HealthCheckResponse>
          health(channel);
      std::promise<grpc::Status> done;
      health.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request,
                       &response, [&done](grpc::Status s) { done.set_value(std::move(s)); });
      status = done.get_future().get();
      Leave(&context);
    }
    const bool serving =
        status.ok() && response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
    if (!status.ok()) {
      res.status = HttpStatusFromGrpc(status.error_code());
      res.set_content(JsonErrorBody(status), "application/json");
      return;
    }
    res.status = serving ? 200 : 503;
    res.set_content(ToJson(response), "application/json");
  });
}

void HttpGateway::Impl::RegisterErrors() {
  // Errors httplib finds itself (a malformed request line or header, a target over 8 KiB, a bad
  // Range) get the API's error shape too, and close the connection: what follows is not known to
  // be a request.
  httplib::Server::HandlerWithResponse on_error = [](const httplib::Request&,
                                                     httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const int status = res.status;
    std::string message = "HTTP error " + std::to_string(status);
    grpc::StatusCode code = grpc::StatusCode::UNKNOWN;
    if (status == 400) {
      message = "malformed HTTP request (its request line or a header)";
      code = grpc::StatusCode::INVALID_ARGUMENT;
    } else if (status == 414) {
      message = "the request target (path and query) is longer than 8192 bytes";
      code = grpc::StatusCode::INVALID_ARGUMENT;
    } else if (status == 416) {
      message = "the Range header is not valid";
      code = grpc::StatusCode::INVALID_ARGUMENT;
    } else if (status == 404) {
      message = "not found";
      code = grpc::StatusCode::NOT_FOUND;
    } else if (status >= 500) {
      code = grpc::StatusCode::INTERNAL;
    }
    SetError(res, status, code, message);
    if (status != 404)
      if (HttpConnection* conn = HttpConnection::Current()) conn->CloseAfterResponse();
    return httplib::Server::HandlerResponse::Handled;
  };
  http->set_error_handler(on_error);
  http->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
        SetError(res, 500, grpc::StatusCode::INTERNAL, "internal error in the HTTP gateway");
      });
  http->set_logger([](const httplib::Request& req, const httplib::Response& res) {
    spdlog::debug("http {} {} -> {}", req.method, api::Quoted(req.path, 120), res.status);
  });
}

HttpGatewayOptions HttpGatewayOptionsFrom(const ServerConfig& config) {
  HttpGatewayOptions o;
  o.listen = config.http_listen;
  // The gateway serves HTTPS with the server's own certificate, key and client CA (mTLS).
  o.tls_cert_file = config.tls_cert_file;
  o.tls_key_file = config.tls_key_file;
  o.tls_client_ca_file = config.tls_client_ca_file;
  o.max_body_bytes = std::size_t(config.max_message_bytes);
  o.max_message_bytes = config.max_message_bytes;
  o.threads = config.http_threads;
  o.max_event_streams = config.http_max_event_streams;
  o.auth_tokens_file = config.auth_tokens_file;
  o.allowed_hosts = http_gate::SplitList(config.http_allowed_hosts);
  o.allowed_origins = http_gate::SplitList(config.http_allowed_origins);
  o.header_timeout = std::chrono::milliseconds(config.http_header_timeout_ms);
  o.body_timeout = std::chrono::milliseconds(config.http_body_timeout_ms);
  o.idle_timeout = std::chrono::milliseconds(config.http_idle_timeout_ms);
  o.keep_alive_requests = config.http_keep_alive_requests;
  o.max_connections = config.http_max_connections;
  return o;
}

HttpGateway::HttpGateway(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Result<std::unique_ptr<HttpGateway>> HttpGateway::Start(const HttpGatewayOptions& options,
                                                        grpc::Server& server) {
  std::string host;
  int port = 0;
  if (!http_gate::SplitHostPort(options.listen, &host, &port))
    return Status::InvalidArgument("--http-listen must be host:port, got '" +
                                   options.listen.substr(0, 80) + "'");
  if (options.tls_cert_file.empty() != options.tls_key_file.empty())
    return Status::InvalidArgument("HTTPS needs both a certificate and a key file");
  if (options.threads < 1) return Status::InvalidArgument("the HTTP gateway needs >= 1 thread");
  if (options.max_event_streams < 1)
    return Status::InvalidArgument("--http-max-event-streams must be >= 1");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->tls = !options.tls_cert_file.empty();

  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  impl->channel = server.InProcessChannel(args);
  impl->stub = pb::PlannerService::NewStub(impl->channel);
  impl->routes = PlannerRoutes(impl->stub.get(), impl.get());
  impl->capabilities = CapabilitiesJson(impl->routes, impl->tls);
  if (Status s = impl->BuildGate(host); !s.ok()) return s;

  HttpTransportOptions t;
  t.tls_cert_file = options.tls_cert_file;
  t.tls_key_file = options.tls_key_file;
  t.tls_client_ca_file = options.tls_client_ca_file;
  t.header_timeout = options.header_timeout;
  t.body_timeout = options.body_timeout;
  t.idle_timeout = options.idle_timeout;
  t.keep_alive_requests = options.keep_alive_requests;
  t.max_connections = options.max_connections;
  t.linger_bytes = options.max_body_bytes;
  t.request_threads = options.threads;
  // A few more than the streams allowed, so the one too many is answered 429 at once.
  t.stream_threads = options.max_event_streams + 4;
  std::vector<std::regex> stream_paths;
  for (const ApiRoute& r : impl->routes) {
    std::vector<std::string> names;
    if (r.open_stream) stream_paths.emplace_back(http_gate::PatternToRegex(r.pattern, &names));
  }
  t.lane_of = [stream_paths](const std::string& method, const std::string& target) {
    if (method != "GET") return HttpLane::kRequest;
    // The path as httplib will route it (decoded, without the query).
    const std::string path = httplib::detail::decode_url(target.substr(0, target.find('?')), false);
    if (path == "/healthz") return HttpLane::kHealth;
    for (const std::regex& r : stream_paths)
      if (std::regex_match(path, r)) return HttpLane::kStream;
    return HttpLane::kRequest;
  };
  Result<std::unique_ptr<HttpTransport>> transport = HttpTransport::Create(t);
  if (!transport.ok()) return transport.status();
  impl->transport = std::move(transport).value();
  impl->http = &impl->transport->server();
  // The gate bounds bodies (413) before httplib would skip over a too-large one.
  impl->http->set_payload_max_length(options.max_body_bytes);
  impl->RegisterGate();
  impl->RegisterApi();
  impl->RegisterHealth();
  impl->RegisterConsole();
  impl->RegisterErrors();

  Result<int> bound = impl->transport->Listen(host, port);
  if (!bound.ok())
    return Status::FailedPrecondition("could not listen for HTTP on '" + options.listen +
                                      "' (address in use, or a bad host:port?)");
  impl->port = bound.value();
  impl->address =
      options.listen.substr(0, options.listen.rfind(':')) + ":" + std::to_string(impl->port);
  return std::unique_ptr<HttpGateway>(new HttpGateway(std::move(impl)));
}

HttpGateway::~HttpGateway() { Shutdown(std::chrono::milliseconds(0)); }

int HttpGateway::port() const { return impl_->port; }
const std::string& HttpGateway::address() const { return impl_->address; }
std::string HttpGateway::console_url() const {
  return std::string(impl_->tls ? "https://" : "http://") + impl_->address + "/";
}
std::uint64_t HttpGateway::bytes_received() const { return impl_->transport->bytes_received(); }
std::uint64_t HttpGateway::bytes_discarded() const { return impl_->transport->bytes_discarded(); }
int HttpGateway::open_connections() const { return impl_->transport->open_connections(); }

void HttpGateway::Shutdown(std::chrono::milliseconds grace) {
  Impl& g = *impl_;
  if (g.stopped) return;
  g.stopped = true;
  {
    std::unique_lock<std::mutex> lock(g.mu);
    g.is_closing = true;
    // Event streams never end by themselves: cancel them now, not after the grace period.
    for (grpc::ClientContext* context : g.streams) context->TryCancel();
    if (!g.idle.wait_for(lock, grace, [&] { return g.active.empty(); })) {
      for (grpc::ClientContext* context : g.active) context->TryCancel();
      g.idle.wait(lock, [&] { return g.active.empty(); });
    }
  }
  g.transport->Stop();
}

}  // namespace rescueplan::server
