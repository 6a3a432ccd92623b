// Manifest JSON <-> proto, and the map files it names -> core MapSetInput.
#include "rescueplan/client/io/manifest.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>

#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/api/json.h"
#include "rescueplan/core/cell_text.h"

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
  return "hypothesis " + std::to_string(index) +
         (h.name().empty() ? "" : " (" + Quoted(h.name()) + ")");
}

Result<MapFileFormat> FormatOf(const ManifestHypothesis& h) {
  switch (h.format()) {
    case rescueplan::v1::MAP_FORMAT_MOVINGAI: return MapFileFormat::kMovingAi;
    case rescueplan::v1::MAP_FORMAT_ROS_YAML: return MapFileFormat::kRosYaml;
    case rescueplan::v1::MAP_FORMAT_TEXT_ROWS: return MapFileFormat::kTextRows;
    default: return InferMapFormat(h.file());
  }
}

// Replaces every -0.0 in the message's double fields by +0.0. Protobuf's JSON printer writes -0.0
// as "-0", which its parser reads back as +0.0, so without this a manifest the client wrote would
// not read back as the same message (found by tests/fuzz/manifest_fuzz.cpp). The two zeros are the
// same origin, weight or gamma, so nothing is lost.
void CanonicaliseZeros(google::protobuf::Message* message) {
  using google::protobuf::FieldDescriptor;
  const google::protobuf::Descriptor* d = message->GetDescriptor();
  const google::protobuf::Reflection* r = message->GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const FieldDescriptor* f = d->field(i);
    if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (f->is_repeated()) {
        for (int k = 0; k < r->FieldSize(*message, f); ++k)
          CanonicaliseZeros(r->MutableRepeatedMessage(message, f, k));
      } else if (r->HasField(*message, f)) {
        CanonicaliseZeros(r->MutableMessage(message, f));
      }
    } else if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
      if (f->is_repeated()) {
        for (int k = 0; k < r->FieldSize(*message, f); ++k)
          if (r->GetRepeatedDouble(*message, f, k) == 0.0) r->SetRepeatedDouble(message, f, k, 0.0);
      } else if ((!f->has_presence() || r->HasField(*message, f)) &&
                 r->GetDouble(*message, f) == 0.0) {
        r->SetDouble(message, f, 0.0);
      }
    }
  }
}

}  // namespace

Result<Manifest> ParseManifestJson(const std::string& json, const std::string& name) {
  Manifest manifest;
  // Unknown fields are an error: a typo such as "wieght" must not silently drop a weight.
  const Status status = rescueplan::api::ParseJsonStrict(json, &manifest);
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
  CanonicaliseZeros(&manifest);
  return manifest;
}

namespace {

// Builds a MapSetInput from a parsed manifest in phases: the header (size, resolution), each
// hypothesis' map, the fixed layer, then the geometry defaults. Errors name the manifest line.
class MapSetInputBuilder {
 public:
  MapSetInputBuilder(const Manifest& manifest, const std::string& base_dir,
                     const std::string& manifest_name, const std::string& json)
      : manifest_(manifest),
        base_dir_(base_dir),
        name_(manifest_name),
        json_(json),
        geometry_source_(manifest_name) {}

  Status ReadHeader() {
    if (manifest_.hypotheses().empty())
      return Status::InvalidArgument(Where(name_, LineOf(json_, "\"hypotheses\"")) +
                                     "the manifest lists no hypotheses");
    if (manifest_.rows() < 0 || manifest_.cols() < 0)
      return Status::InvalidArgument(
          Where(name_, LineOf(json_, manifest_.rows() < 0 ? "\"rows\"" : "\"cols\"")) +
          "rows and cols must be > 0 (or 0 to take them from the maps)");
    input_.rows = manifest_.rows();
    input_.cols = manifest_.cols();
    input_.normalise_weights = manifest_.normalise_weights();
    // Resolution and origin: the manifest's when set, else the first ROS map's, else defaults.
    if (manifest_.has_resolution()) resolution_ = manifest_.resolution();
    if (manifest_.has_origin_x()) origin_x_ = manifest_.origin_x();
    if (manifest_.has_origin_y()) origin_y_ = manifest_.origin_y();
    if (resolution_ && !(std::isfinite(*resolution_) && *resolution_ > 0))
      return Status::InvalidArgument(Where(name_, LineOf(json_, "\"resolution\"")) +
                                     "resolution must be finite and > 0, got " +
                                     std::to_string(*resolution_));
    return Status::Ok();
  }

  Status AddHypothesis(int i) {
    const ManifestHypothesis& h = manifest_.hypotheses(i);
    const std::string what = HypothesisLabel(i, h);
    const int line = LineOf(json_, Quoted(h.file()));
    if (h.file().empty())
      return Status::InvalidArgument(Where(name_, 0) + what + " has no \"file\"");
    Result<MapFileFormat> format = FormatOf(h);
    if (!format.ok())
      return Status::InvalidArgument(Where(name_, line) + what + ": " + format.status().message());
    Result<Grid> grid = ReadChecked(h.file(), *format, what, line);
    if (!grid.ok()) return grid.status();
    input_.hypotheses.push_back(Hypothesis{h.name(), h.weight(), std::move(grid).value()});
    return Status::Ok();
  }

  Status AddFixedLayer() {
    if (manifest_.fixed_layer_file().empty()) return Status::Ok();
    const int line = LineOf(json_, Quoted(manifest_.fixed_layer_file()));
    Result<MapFileFormat> format = InferMapFormat(manifest_.fixed_layer_file());
    if (!format.ok())
      return Status::InvalidArgument(Where(name_, line) +
                                     "fixed layer: " + format.status().message());
    Result<Grid> grid = ReadChecked(manifest_.fixed_layer_file(), *format, "fixed layer", line);
    if (!grid.ok()) return grid.status();
    input_.fixed_layer = std::move(grid).value();
    return Status::Ok();
  }

  MapSetInput Finish() {
    input_.resolution = resolution_.value_or(1.0);
    input_.origin_x = origin_x_.value_or(0.0);
    input_.origin_y = origin_y_.value_or(0.0);
    return std::move(input_);
  }

 private:
  // Reads one map file and checks it against the size and ROS geometry seen so far.
  Result<Grid> ReadChecked(const std::string& relative, MapFileFormat format,
                           const std::string& what, int line) {
    const std::string file = JoinPath(base_dir_, relative);
    Result<LoadedMap> map = ReadMapFile(file, format);
    if (!map.ok()) return map.status();
    if (Status s = CheckSize(map->grid, what, file, line); !s.ok()) return s;
    if (Status s = CheckRos(*map, what, file, line); !s.ok()) return s;
    return std::move(map->grid);
  }

  // The first map sets rows/cols left 0 by the manifest; every other map must match.
  Status CheckSize(const Grid& g, const std::string& what, const std::string& file, int line) {
    if (input_.rows == 0 && input_.cols == 0) {
      input_.rows = g.rows();
      input_.cols = g.cols();
      return Status::Ok();
    }
    if ((input_.rows != 0 && g.rows() != input_.rows) ||
        (input_.cols != 0 && g.cols() != input_.cols))
      return Status::InvalidArgument(
          Where(name_, line) + what + ": map " + file + " is " + std::to_string(g.rows()) +
          " rows x " + std::to_string(g.cols()) + " cols, expected " + std::to_string(input_.rows) +
          " x " + std::to_string(input_.cols));
    if (input_.rows == 0) input_.rows = g.rows();
    if (input_.cols == 0) input_.cols = g.cols();
    return Status::Ok();
  }

  // A ROS map's resolution and origin must agree with the manifest's or the first ROS map's.
  Status CheckRos(const LoadedMap& m, const std::string& what, const std::string& file, int line) {
    if (!m.ros) return Status::Ok();
    auto agree = [&](std::optional<double>& slot, double v, const char* field) -> Status {
      if (!slot) {
        slot = v;
        return Status::Ok();
      }
      if (std::fabs(*slot - v) > 1e-9)
        return Status::InvalidArgument(Where(name_, line) + what + ": " + file + " has " + field +
                                       " " + std::to_string(v) + ", but " + geometry_source_ +
                                       " gives " + std::to_string(*slot));
      return Status::Ok();
    };
    if (Status s = agree(resolution_, m.ros->resolution, "resolution"); !s.ok()) return s;
    if (Status s = agree(origin_x_, m.ros->origin_x, "origin x"); !s.ok()) return s;
    if (Status s = agree(origin_y_, m.ros->origin_y, "origin y"); !s.ok()) return s;
    if (!manifest_.has_resolution() || !manifest_.has_origin_x() || !manifest_.has_origin_y())
      geometry_source_ = file;
    return Status::Ok();
  }

  const Manifest& manifest_;
  const std::string& base_dir_;
  const std::string& name_;
  const std::string& json_;
  MapSetInput input_;
  std::optional<double> resolution_, origin_x_, origin_y_;
  std::string geometry_source_;  // Who set the geometry, for mismatch messages.
};

}  // namespace

Result<MapSetInput> BuildMapSetInput(const Manifest& manifest, const std::string& base_dir,
                                     const std::string& manifest_name, const std::string& json) {
  MapSetInputBuilder builder(manifest, base_dir, manifest_name, json);
  if (Status s = builder.ReadHeader(); !s.ok()) return s;
  for (int i = 0; i < manifest.hypotheses_size(); ++i)
    if (Status s = builder.AddHypothesis(i); !s.ok()) return s;
  if (Status s = builder.AddFixedLayer(); !s.ok()) return s;
  return builder.Finish();
}

Result<std::vector<ManifestQueryInput>> ManifestQueries(const Manifest& manifest, int rows,
                                                        int cols,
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
        return Status::InvalidArgument(
            manifest_name + ": " + what + ": " + label + " " + FormatCell(cell) +
            " is outside the " + std::to_string(rows) + " x " + std::to_string(cols) + " grid");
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
