// `rescueplan upload`: create a session and stream hypotheses into it (see upload.h).
#include <unistd.h>

#include <iostream>

#include "rescueplan/client/backend.h"
#include "rescueplan/v1/planner.grpc.pb.h"
#include "rescueplan/client/upload.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

// A one-line progress bar redrawn in place with '\r'; only used when stderr is a terminal.
class ProgressBar {
 public:
  ProgressBar(bool enabled, std::size_t total) : enabled_(enabled), total_(total ? total : 1) {}
  void Update(std::size_t done, const std::string& what) {
    if (!enabled_) return;
    const int width = 30;
    const int filled = int(double(done) / total_ * width);
    std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] "
              << int(100.0 * done / total_) << "% " << what << "   " << std::flush;
  }
  void Finish() {
    if (enabled_) std::cerr << "\r" << std::string(70, ' ') << "\r" << std::flush;
  }

 private:
  bool enabled_;
  std::size_t total_;
};

// Sends `grid` as row chunks of one byte per cell. `first` carries the header fields.
template <typename Fill>
bool StreamGrid(grpc::ClientWriter<pb::UploadHypothesesRequest>* writer, const Grid& grid,
                pb::UploadHypothesesRequest first, Fill chunk_of, ProgressBar* bar,
                std::size_t* done, const std::string& what, int* messages) {
  const int rows_per_chunk = std::max<int>(1, int(kUploadChunkBytes / std::max(1, grid.cols())));
  for (int r0 = 0; r0 < grid.rows(); r0 += rows_per_chunk) {
    const int r1 = std::min(grid.rows(), r0 + rows_per_chunk);
    pb::UploadHypothesesRequest message = r0 == 0 ? first : pb::UploadHypothesesRequest();
    const auto begin = grid.data().begin() + std::ptrdiff_t(r0) * grid.cols();
    const auto end = grid.data().begin() + std::ptrdiff_t(r1) * grid.cols();
    chunk_of(&message, r0 != 0, std::string(begin, end));
    if (!writer->Write(message)) return false;
    ++*messages;
    *done += std::size_t(r1 - r0) * grid.cols();
    bar->Update(*done, what);
  }
  return true;
}

}  // namespace

Outcome UploadMapSource(const std::shared_ptr<grpc::Channel>& channel, const MapSource& source,
                        const UploadSettings& settings, UploadResult* result) {
  // Validate locally first: the map set must be acceptable before anything reaches the server.
  std::shared_ptr<const MapSet> check;
  if (Outcome bad = BuildMapSet(source.input, &check)) return bad;

  auto stub = pb::PlannerService::NewStub(channel);
  std::string session_id = settings.session_id;
  if (session_id.empty()) {
    pb::CreateSessionRequest request;
    request.set_rows(source.input.rows);
    request.set_cols(source.input.cols);
    request.set_resolution(source.input.resolution);
    request.set_origin_x(source.input.origin_x);
    request.set_origin_y(source.input.origin_y);
    request.set_label(source.label);
    request.set_ttl_seconds(settings.ttl_seconds);
    pb::CreateSessionResponse response;
    if (Outcome bad = CallRemote(*stub, &pb::PlannerService::Stub::CreateSession, request,
                                 &response, settings.timeout_seconds))
      return bad;
    session_id = response.session().session_id();
  }

  std::size_t total =
      source.input.hypotheses.size() * std::size_t(source.input.rows) * source.input.cols;
  if (source.input.fixed_layer.size() > 0) total += source.input.fixed_layer.size();
  ProgressBar bar(settings.progress, total);
  std::size_t done = 0;
  int messages = 0;

  grpc::ClientContext context;
  SetTimeout(&context, settings.timeout_seconds);
  pb::UploadHypothesesResponse response;
  std::unique_ptr<grpc::ClientWriter<pb::UploadHypothesesRequest>> writer =
      stub->UploadHypotheses(&context, &response);
  pb::UploadHypothesesRequest header;
  header.set_session_id(session_id);
  header.set_mode(settings.append ? pb::UPLOAD_MODE_APPEND : pb::UPLOAD_MODE_REPLACE);
  header.set_normalise_weights(source.input.normalise_weights);
  bool alive = true;
  const int n = int(source.input.hypotheses.size());
  for (int i = 0; i < n && alive; ++i) {
    const Hypothesis& h = source.input.hypotheses[i];
    pb::UploadHypothesesRequest first = i == 0 ? header : pb::UploadHypothesesRequest();
    alive = StreamGrid(
        writer.get(), h.grid, first,
        [&](pb::UploadHypothesesRequest* m, bool continuation, std::string cells) {
          pb::HypothesisChunk* chunk = m->mutable_hypothesis();
          chunk->set_continuation(continuation);
          if (!continuation) {
            chunk->set_name(h.name);
            chunk->set_weight(h.weight);
          }
          chunk->set_cells(std::move(cells));
        },
        &bar, &done, "hypothesis " + std::to_string(i + 1) + "/" + std::to_string(n), &messages);
  }
  if (alive && source.input.fixed_layer.size() > 0) {
    alive = StreamGrid(
        writer.get(), source.input.fixed_layer, pb::UploadHypothesesRequest(),
        [&](pb::UploadHypothesesRequest* m, bool continuation, std::string cells) {
          pb::FixedLayerChunk* chunk = m->mutable_fixed_layer();
          chunk->set_continuation(continuation);
          chunk->set_cells(std::move(cells));
        },
        &bar, &done, "fixed layer", &messages);
  }
  // A failed Write means the server closed the stream; Finish tells why.
  if (alive) writer->WritesDone();
  const grpc::Status s = writer->Finish();
  bar.Finish();
  if (!s.ok()) return FromGrpc(s);
  result->session_id = session_id;
  result->hypotheses = response.hypotheses_received();
  result->messages = messages;
  result->generation = response.session().generation();
  return std::nullopt;
}

namespace {

struct UploadCommandOptions {
  std::string address = DefaultAddress();
  std::string session;
  bool append = false;
  std::uint32_t ttl = 0;
  double timeout = 60;
  bool no_progress = false;
  MapSourceOptions source;
};

int RunUpload(const UploadCommandOptions& o) {
  Result<MapSource> source = LoadMapSource(o.source);
  if (!source.ok()) return ReportFailure("upload", FromStatus(source.status()));
  UploadSettings settings;
  settings.session_id = o.session;
  settings.append = o.append;
  settings.ttl_seconds = o.ttl;
  settings.timeout_seconds = o.timeout;
  settings.progress = !o.no_progress && isatty(STDERR_FILENO) != 0;
  UploadResult result;
  if (Outcome bad = UploadMapSource(MakeChannel(o.address), *source, settings, &result)) {
    return ReportFailure("upload", *bad);
  }
  std::cout << result.session_id << std::endl;
  return kExitOk;
}

}  // namespace

void AddUploadCommand(CLI::App& app, int* exit_code) {
  auto [sub, o] = AddSubcommand(
      app, "upload", RunUpload, exit_code,
      "Create a session (or use --session) and stream hypotheses into it from map files; prints "
      "the session id");
  AddAddressOption(sub, &o->address);
  sub->add_option("--session", o->session, "Upload into this existing session instead");
  sub->add_flag("--append", o->append, "Add to the session's hypotheses instead of replacing them");
  sub->add_option("--ttl", o->ttl,
                  "Idle time-to-live of a new session, seconds (0: server default)");
  sub->add_option("--timeout", o->timeout, "Deadline of each call, seconds");
  sub->add_flag("--no-progress", o->no_progress, "Never draw the progress bar");
  AddMapSourceOptions(sub, &o->source);
}

}  // namespace rescueplan::client
