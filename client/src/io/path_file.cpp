// Path files for evaluate (see path_file.h).
#include "rescueplan/client/io/path_file.h"

#include <google/protobuf/util/json_util.h>

#include <sstream>

#include "rescueplan/client/io/cell_args.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::client {
namespace {

namespace pb = rescueplan::v1;

std::vector<Cell> FromProto(const google::protobuf::RepeatedPtrField<pb::Cell>& cells) {
  std::vector<Cell> out;
  out.reserve(cells.size());
  for (const pb::Cell& c : cells) out.push_back({c.row(), c.col()});
  return out;
}

Result<std::vector<Cell>> ParseJson(const std::string& text, std::size_t first,
                                    const std::string& name) {
  google::protobuf::util::JsonParseOptions strict;
  if (text[first] == '[') {
    pb::EvaluatePathRequest request;
    const auto s =
        google::protobuf::util::JsonStringToMessage("{\"path\": " + text + "}", &request, strict);
    if (!s.ok())
      return Status::InvalidArgument(
          name +
          ": not a JSON list of cells {\"row\": R, \"col\": C}: " + std::string(s.message()));
    return FromProto(request.path());
  }
  pb::EvaluatePathRequest request;
  const auto s = google::protobuf::util::JsonStringToMessage(text, &request, strict);
  if (s.ok()) return FromProto(request.path());
  pb::PlanResponse plan;
  if (google::protobuf::util::JsonStringToMessage(text, &plan, strict).ok())
    return FromProto(plan.primary().planning_path());
  return Status::InvalidArgument(
      name +
      ": JSON is neither {\"path\": [...]} nor a plan response: " + std::string(s.message()));
}

}  // namespace

Result<std::vector<Cell>> ParsePathText(const std::string& text, const std::string& name) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return Status::InvalidArgument(name + ": empty path file");
  if (text[first] == '[' || text[first] == '{') return ParseJson(text, first, name);
  std::vector<Cell> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    Result<Cell> cell = ParseCellArg(line.substr(b), "cell");
    if (!cell.ok())
      return Status::InvalidArgument(name + ":" + std::to_string(number) +
                                     ": expected 'row col' (0-based integers), got '" +
                                     line.substr(b, 40) + "'");
    out.push_back(*cell);
  }
  return out;
}

Result<std::vector<Cell>> ReadPathFile(const std::string& path) {
  Result<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParsePathText(*text, path);
}

}  // namespace rescueplan::client
