// The HTTP listener: cpp-httplib server, route registration, console files, health, shutdown.
#include "rescueplan/server/http/http_gateway.h"

#include <httplib.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <algorithm>
#include <condition_variable>
#include <future>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include <grpcpp/generic/generic_stub.h>

#include "rescueplan/server/http/console_assets.h"
#include "grpc/health/v1/health.pb.h"
#include "rescueplan/server/http/http_api.h"

namespace rescueplan::server {
namespace {

// Nothing on the console page may come from elsewhere, and nothing may frame it.
constexpr const char* kContentSecurityPolicy =
    "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; script-src 'self'; "
    "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'";

// An event stream with nothing to say writes a comment this often (how a vanished client shows).
constexpr std::chrono::seconds kKeepAlive(10);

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

}  // namespace

struct HttpGateway::Impl final : CallGate {
  HttpGatewayOptions options;
  std::unique_ptr<httplib::Server> http;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<pb::PlannerService::Stub> stub;
  std::vector<ApiRoute> routes;
  std::string capabilities;
  std::thread thread;
  int port = 0;
  std::string address;
  bool tls = false;
  bool stopped = false;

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
  // Each open stream holds one HTTP thread: at most half of them, so calls still get through.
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
  std::size_t MaxStreams() const { return std::max<std::size_t>(1, options.threads / 2); }

  void RegisterApi();
  void RegisterConsole();
  void RegisterHealth();
  void RegisterErrors();
};

namespace {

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

}  // namespace

void HttpGateway::Impl::RegisterApi() {
  for (const ApiRoute& route : routes) {
    std::vector<std::string> names;
    const std::string regex = PatternToRegex(route.pattern, &names);
    httplib::Server::Handler handler = [&route, names](const httplib::Request& req,
                                                       httplib::Response& res) {
      ApiRequest in;
      in.body = req.body;
      // Query parameters from the URL only: httplib's req.params also holds a form-encoded
      // body (curl -d sends one), which here is JSON whatever its Content-Type.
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
    };
    if (route.method == "GET") http->Get(regex, handler);
    else if (route.method == "POST") http->Post(regex, handler);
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
      res.status = 404;
      res.set_content(JsonErrorBody(404, grpc::StatusCode::NOT_FOUND,
                                    "no console file '" + path.substr(0, 80) + "'"),
                      "application/json");
      return;
    }
    res.set_content(reinterpret_cast<const char*>(asset->data), asset->size, asset->content_type);
    res.set_header("Content-Security-Policy", kContentSecurityPolicy);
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
  const std::size_t limit = options.max_body_bytes;
  // Errors httplib detects itself get the API's JSON error shape too.
  httplib::Server::HandlerWithResponse on_error = [limit](const httplib::Request& req,
                                                          httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string body;
    if (res.status == 404)
      body = JsonErrorBody(404, grpc::StatusCode::NOT_FOUND,
                           "no route " + req.method + " " + req.path.substr(0, 80));
    else if (res.status == 413)
      body = JsonErrorBody(413, grpc::StatusCode::RESOURCE_EXHAUSTED,
                           "the request body is larger than " + std::to_string(limit) +
                               " bytes (the server's --max-message-bytes)");
    else if (res.status == 400)
      body = JsonErrorBody(400, grpc::StatusCode::INVALID_ARGUMENT, "malformed HTTP request");
    else
      body = JsonErrorBody(res.status, grpc::StatusCode::UNKNOWN,
                           "HTTP error " + std::to_string(res.status));
    res.set_content(body, "application/json");
    return httplib::Server::HandlerResponse::Handled;
  };
  http->set_error_handler(on_error);
  http->set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
        res.status = 500;
        res.set_content(
            JsonErrorBody(500, grpc::StatusCode::INTERNAL, "internal error in the HTTP gateway"),
            "application/json");
      });
  http->set_logger([](const httplib::Request& req, const httplib::Response& res) {
    spdlog::debug("http {} {} -> {}", req.method, req.path.substr(0, 120), res.status);
  });
}

HttpGateway::HttpGateway(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Result<std::unique_ptr<HttpGateway>> HttpGateway::Start(const HttpGatewayOptions& options,
                                                        grpc::Server& server) {
  std::string host;
  int port = 0;
  if (!SplitHostPort(options.listen, &host, &port))
    return Status::InvalidArgument("--http-listen must be host:port, got '" +
                                   options.listen.substr(0, 80) + "'");
  if (options.tls_cert_file.empty() != options.tls_key_file.empty())
    return Status::InvalidArgument("HTTPS needs both a certificate and a key file");
  if (options.threads < 1) return Status::InvalidArgument("the HTTP gateway needs >= 1 thread");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->tls = !options.tls_cert_file.empty();
  if (impl->tls) {
    const char* ca =
        options.tls_client_ca_file.empty() ? nullptr : options.tls_client_ca_file.c_str();
    impl->http = std::make_unique<httplib::SSLServer>(options.tls_cert_file.c_str(),
                                                      options.tls_key_file.c_str(), ca);
  } else {
    impl->http = std::make_unique<httplib::Server>();
  }
  if (!impl->http->is_valid())
    return Status::InvalidArgument("cannot load the HTTPS certificate / key ('" +
                                   options.tls_cert_file + "', '" + options.tls_key_file + "')");

  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  impl->channel = server.InProcessChannel(args);
  impl->stub = pb::PlannerService::NewStub(impl->channel);
  impl->routes = PlannerRoutes(impl->stub.get(), impl.get());
  impl->capabilities = CapabilitiesJson(impl->routes, impl->tls);

  const int threads = options.threads;
  impl->http->new_task_queue = [threads] { return new httplib::ThreadPool(std::size_t(threads)); };
  impl->http->set_payload_max_length(options.max_body_bytes);
  // SO_REUSEADDR only: unlike httplib's default (which adds SO_REUSEPORT), a second server on a
  // port in use fails to bind instead of silently sharing it.
  impl->http->set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  impl->RegisterApi();
  impl->RegisterHealth();
  impl->RegisterConsole();
  impl->RegisterErrors();

  if (port == 0) {
    impl->port = impl->http->bind_to_any_port(host);
    if (impl->port <= 0) impl->port = 0;
  } else if (impl->http->bind_to_port(host, port)) {
    impl->port = port;
  }
  if (impl->port == 0)
    return Status::FailedPrecondition("could not listen for HTTP on '" + options.listen +
                                      "' (address in use, or a bad host:port?)");
  impl->address =
      options.listen.substr(0, options.listen.rfind(':')) + ":" + std::to_string(impl->port);
  impl->thread = std::thread([http = impl->http.get()] { http->listen_after_bind(); });
  // httplib's stop() does nothing until the listen loop runs, so a Shutdown right after Start
  // would leave the thread listening: wait (bounded) for the loop to start.
  for (int i = 0; i < 5000 && !impl->http->is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  return std::unique_ptr<HttpGateway>(new HttpGateway(std::move(impl)));
}

HttpGateway::~HttpGateway() { Shutdown(std::chrono::milliseconds(0)); }

int HttpGateway::port() const { return impl_->port; }
const std::string& HttpGateway::address() const { return impl_->address; }
std::string HttpGateway::console_url() const {
  return std::string(impl_->tls ? "https://" : "http://") + impl_->address + "/";
}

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
  g.http->stop();
  if (g.thread.joinable()) g.thread.join();
}

}  // namespace rescueplan::server
