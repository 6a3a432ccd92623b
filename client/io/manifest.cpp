// Manifest JSON <-> proto, and the map files it names -> core MapSetInput.
#include "io/manifest.h"

#include <algorithm>
#include <cmath>

#include <google/protobuf/util/json_util.h>

#include "io/map_formats.h"

namespace rescueplan::client {
namespace {

using rescueplan::v1::Manifest;
using rescueplan::v1::ManifestHypothesis;

// 1-based line of the first occurrence of `needle` in `text`, or 0 when absent.
int LineOf(const std::string& text, const std::string& needle) {
  if (needle.empty()) return 0;
  const std::size_t at = text.find(needle);
  if (at == std::string::npos) return 0;
  int line = 1;
  for (std::size_t i = 0; i < at; ++i)
    if (text[i] == '\n') ++line;
  return line;
}

// "name:7: " when the line is known, else "name: ".
std::string Where(const std::string& name, int line) {
  return line > 0 ? name + ":" + std::to_string(line) + ": " : name + ": ";
}

std::string Quoted(const std::string& s) { return "\"" + s + "\""; }

std::string HypothesisLabel(int index, const ManifestHypothesis& h) {
  return "hypothesis " + std::to_string(index) + (h.name().empty() ? "" : " (" + Quoted(h.name()) + ")");
}

Result<MapFileFormat> FormatOf(const ManifestHypothesis& h) {
  switch (h.format()) {
    case rescueplan::v1::MAP_FORMAT_MOVINGAI: return MapFileFormat::kMovingAi;
    case rescueplan::v1::MAP_FORMAT_ROS_YAML: return MapFileFormat::kRosYaml;
    case rescueplan::v1::MAP_FORMAT_TEXT_ROWS: return MapFileFormat::kTextRows;
    default: return InferMapFormat(h.file());
  }
}

}  // namespace

Result<Manifest> ParseManifestJson(const std::string& json, const std::string& name) {
  Manifest manifest;
  google::protobuf::util::JsonParseOptions options;
  // Unknown fields are an error: a typo such as "wieght" must not silently drop a weight.
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &manifest, options);
  if (!status.ok()) {
    // protobuf's message holds no line number. Its parser appends the text around the error and
    // a caret line ("^" indented to the error's offset in that text); finding that text in the
    // file gives the line.
    std::string message(status.message());
    int line = 0;
    const std::size_t nl = message.find('\n');
    const std::size_t last_nl = message.rfind('\n');
    if (nl != std::string::npos && last_nl > nl) {
      const std::string context = message.substr(nl + 1, last_nl - nl - 1);
      const std::size_t caret = message.find('^', last_nl);
      const std::size_t at = context.empty() ? std::string::npos : json.find(context);
      if (at != std::string::npos && caret != std::string::npos) {
        const std::size_t pos = std::min(json.size(), at + (caret - last_nl - 1));
        line = 1;
        for (std::size_t i = 0; i < pos; ++i)
          if (json[i] == '\n') ++line;
      }
      message = message.substr(0, nl);
    }
    // Keep the one line the CLI prints readable.
    for (char& c : message)
      if (c == '\n') c = ' ';
    return Status::InvalidArgument(Where(name, line) + "invalid manifest JSON: " + message);
  }
  return manifest;
}

Result<MapSetInput> BuildMapSetInput(const Manifest& manifest, const std::string& base_dir,
                                     const std::string& manifest_name, const std::string& json) {
  if (manifest.hypotheses().empty())
    return Status::InvalidArgument(Where(manifest_name, LineOf(json, "\"hypotheses\"")) +
                                   "the manifest lists no hypotheses");
  if (manifest.rows() < 0 || manifest.cols() < 0)
    return Status::InvalidArgument(Where(manifest_name, LineOf(json, manifest.rows() < 0 ? "\"rows\"" : "\"cols\"")) +
                                   "rows and cols must be > 0 (or 0 to take them from the maps)");
  MapSetInput input;
  input.rows = manifest.rows();
  input.cols = manifest.cols();
  input.normalise_weights = manifest.normalise_weights();

  // Resolution and origin: the manifest's when set, else the first ROS map's, else defaults.
  std::optional<double> resolution, origin_x, origin_y;
  if (manifest.has_resolution()) resolution = manifest.resolution();
  if (manifest.has_origin_x()) origin_x = manifest.origin_x();
  if (manifest.has_origin_y()) origin_y = manifest.origin_y();
  if (resolution && !(std::isfinite(*resolution) && *resolution > 0))
    return Status::InvalidArgument(Where(manifest_name, LineOf(json, "\"resolution\"")) +
                                   "resolution must be finite and > 0, got " +
                                   std::to_string(*resolution));
  std::string geometry_source = manifest_name;  // Who set the geometry, for mismatch messages.

  auto check_size = [&](const Grid& g, const std::string& what, const std::string& file,
                        int line) -> Status {
    if (input.rows == 0 && input.cols == 0) {
      input.rows = g.rows();
      input.cols = g.cols();
      return Status::Ok();
    }
    if ((input.rows != 0 && g.rows() != input.rows) || (input.cols != 0 && g.cols() != input.cols))
      return Status::InvalidArgument(Where(manifest_name, line) + what + ": map " + file + " is " +
                                     std::to_string(g.rows()) + " rows x " +
                                     std::to_string(g.cols()) + " cols, expected " +
                                     std::to_string(input.rows) + " x " +
                                     std::to_string(input.cols));
    if (input.rows == 0) input.rows = g.rows();
    if (input.cols == 0) input.cols = g.cols();
    return Status::Ok();
  };
  auto check_ros = [&](const LoadedMap& m, const std::string& what, const std::string& file,
                       int line) -> Status {
    if (!m.ros) return Status::Ok();
    auto agree = [&](std::optional<double>& slot, double v, const char* field) -> Status {
      if (!slot) {
        slot = v;
        return Status::Ok();
      }
      if (std::fabs(*slot - v) > 1e-9)
        return Status::InvalidArgument(Where(manifest_name, line) + what + ": " + file + " has " +
                                       field + " " + std::to_string(v) + ", but " +
                                       geometry_source + " gives " + std::to_string(*slot));
      return Status::Ok();
    };
    if (Status s = agree(resolution, m.ros->resolution, "resolution"); !s.ok()) return s;
    if (Status s = agree(origin_x, m.ros->origin_x, "origin x"); !s.ok()) return s;
    if (Status s = agree(origin_y, m.ros->origin_y, "origin y"); !s.ok()) return s;
    if (!manifest.has_resolution() || !manifest.has_origin_x() || !manifest.has_origin_y())
      geometry_source = file;
    return Status::Ok();
  };

  for (int i = 0; i < manifest.hypotheses_size(); ++i) {
    const ManifestHypothesis& h = manifest.hypotheses(i);
    const std::string what = HypothesisLabel(i, h);
    const int line = LineOf(json, Quoted(h.file()));
    if (h.file().empty())
      return Status::InvalidArgument(Where(manifest_name, 0) + what + " has no \"file\"");
    Result<MapFileFormat> format = FormatOf(h);
    if (!format.ok())
      return Status::InvalidArgument(Where(manifest_name, line) + what + ": " +
                                     format.status().message());
    const std::string file = JoinPath(base_dir, h.file());
    Result<LoadedMap> map = ReadMapFile(file, *format);
    if (!map.ok()) return Status(map.status().code(), map.status().message());
    if (Status s = check_size(map->grid, what, file, line); !s.ok()) return s;
    if (Status s = check_ros(*map, what, file, line); !s.ok()) return s;
    Hypothesis hyp;
    hyp.name = h.name();
    hyp.weight = h.weight();
    hyp.grid = std::move(map->grid);
    input.hypotheses.push_back(std::move(hyp));
  }
  if (!manifest.fixed_layer_file().empty()) {
    const int line = LineOf(json, Quoted(manifest.fixed_layer_file()));
    Result<MapFileFormat> format = InferMapFormat(manifest.fixed_layer_file());
    if (!format.ok())
      return Status::InvalidArgument(Where(manifest_name, line) + "fixed layer: " +
                                     format.status().message());
    const std::string file = JoinPath(base_dir, manifest.fixed_layer_file());
    Result<LoadedMap> map = ReadMapFile(file, *format);
    if (!map.ok()) return map.status();
    if (Status s = check_size(map->grid, "fixed layer", file, line); !s.ok()) return s;
    if (Status s = check_ros(*map, "fixed layer", file, line); !s.ok()) return s;
    input.fixed_layer = std::move(map->grid);
  }
  input.resolution = resolution.value_or(1.0);
  input.origin_x = origin_x.value_or(0.0);
  input.origin_y = origin_y.value_or(0.0);
  return input;
}

Result<std::vector<ManifestQueryInput>> ManifestQueries(const Manifest& manifest, int rows, int cols,
                                                        const std::string& manifest_name) {
  std::vector<ManifestQueryInput> out;
  for (int q = 0; q < manifest.queries_size(); ++q) {
    const auto& mq = manifest.queries(q);
    const std::string what =
        "query " + std::to_string(q) + (mq.name().empty() ? "" : " (" + Quoted(mq.name()) + ")");
    if (!mq.has_start() || !mq.has_goal())
      return Status::InvalidArgument(manifest_name + ": " + what + " needs both start and goal");
    ManifestQueryInput in;
    in.name = mq.name().empty() ? "query" + std::to_string(q + 1) : mq.name();
    in.start = {mq.start().row(), mq.start().col()};
    in.goal = {mq.goal().row(), mq.goal().col()};
    for (const auto& [label, cell] : {std::pair{"start", in.start}, std::pair{"goal", in.goal}}) {
      if (cell.row < 0 || cell.col < 0 || cell.row >= rows || cell.col >= cols)
        return Status::InvalidArgument(manifest_name + ": " + what + ": " + label + " (" +
                                       std::to_string(cell.row) + ", " + std::to_string(cell.col) +
                                       ") is outside the " + std::to_string(rows) + " x " +
                                       std::to_string(cols) + " grid");
    }
    if (mq.has_gamma()) {
      if (!std::isfinite(mq.gamma()) || mq.gamma() < 1)
        return Status::InvalidArgument(manifest_name + ": " + what +
                                       ": gamma must be finite and >= 1, got " +
                                       std::to_string(mq.gamma()));
      in.gamma = mq.gamma();
    }
    out.push_back(std::move(in));
  }
  return out;
}

Result<LoadedManifest> LoadManifest(const std::string& path) {
  Result<std::string> json = ReadWholeFile(path);
  if (!json.ok()) return json.status();
  Result<Manifest> manifest = ParseManifestJson(*json, path);
  if (!manifest.ok()) return manifest.status();
  Result<MapSetInput> input = BuildMapSetInput(*manifest, DirName(path), path, *json);
  if (!input.ok()) return input.status();
  Result<std::vector<ManifestQueryInput>> queries =
      ManifestQueries(*manifest, input->rows, input->cols, path);
  if (!queries.ok()) return queries.status();
  LoadedManifest out;
  out.path = path;
  out.manifest = std::move(*manifest);
  out.input = std::move(*input);
  out.queries = std::move(*queries);
  return out;
}

std::string FormatManifestJson(const Manifest& manifest) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  std::string out;
  // Printing a valid message cannot fail.
  (void)google::protobuf::util::MessageToJsonString(manifest, &out, options);
  if (out.empty() || out.back() != '\n') out.push_back('\n');
  return out;
}

Status WriteManifest(const Manifest& manifest, const std::string& path) {
  return WriteWholeFile(path, FormatManifestJson(manifest));
}

}  // namespace rescueplan::client
