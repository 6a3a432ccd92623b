// Map files by format, text rows, writers and file helpers (see map_formats.h). PGM images are
// read in pgm.cpp, ROS map_server YAML in ros_yaml.cpp.
#include "rescueplan/client/io/map_formats.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "rescueplan/client/io/text_util.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/core/movingai.h"

namespace rescueplan::client {
namespace {

using io_detail::At;
using io_detail::EndsWith;

// Splits into lines (without '\n'; a trailing '\r' is dropped).
std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    std::string line = text.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    pos = nl + 1;
  }
  return lines;
}

}  // namespace

Result<MapFileFormat> InferMapFormat(const std::string& path) {
  if (EndsWith(path, ".map")) return MapFileFormat::kMovingAi;
  if (EndsWith(path, ".yaml") || EndsWith(path, ".yml")) return MapFileFormat::kRosYaml;
  if (EndsWith(path, ".txt")) return MapFileFormat::kTextRows;
  return Status::InvalidArgument(path +
                                 ": cannot tell the map format from the extension (expected .map "
                                 "MovingAI, .yaml ROS map_server or .txt text rows)");
}

// ---------------------------------------------------------------------------------------------
// Text rows

Result<Grid> ParseTextRows(const std::string& text, const std::string& name) {
  const std::vector<std::string> lines = SplitLines(text);
  std::vector<std::string> rows;
  std::vector<int> row_line;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::string l = lines[i];
    while (!l.empty() && (l.back() == ' ' || l.back() == '\t')) l.pop_back();
    if (l.empty() || l[0] == ';') continue;
    rows.push_back(l);
    row_line.push_back(int(i) + 1);
  }
  if (rows.empty()) return Status::InvalidArgument(name + ": no map rows (empty file?)");
  const std::size_t width = rows[0].size();
  Grid grid(int(rows.size()), int(width));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (rows[r].size() != width)
      return Status::InvalidArgument(At(name, row_line[r]) + "row " + std::to_string(r) + " has " +
                                     std::to_string(rows[r].size()) + " cells, row 0 has " +
                                     std::to_string(width));
    for (std::size_t c = 0; c < width; ++c) {
      const char ch = rows[r][c];
      const int v = CellCharValue(ch);
      if (v < 0)
        return Status::InvalidArgument(At(name, row_line[r]) + "unknown character '" +
                                       std::string(1, ch) + "' at column " + std::to_string(c) +
                                       " (use " + AcceptedCellChars() + ")");
      grid.SetBlocked(int(r), int(c), v == 1);
    }
  }
  return grid;
}

Result<Grid> ReadTextRows(const std::string& path) {
  Result<std::string> text = ReadWholeFile(path);
  if (!text.ok()) return text.status();
  return ParseTextRows(*text, path);
}

Result<LoadedMap> ReadMapFile(const std::string& path, MapFileFormat format) {
  LoadedMap out;
  out.format = format;
  switch (format) {
    case MapFileFormat::kMovingAi: {
      Result<Grid> g = ReadMovingAiMap(path);
      if (!g.ok()) return g.status();
      out.grid = std::move(*g);
      return out;
    }
    case MapFileFormat::kRosYaml: {
      Result<RosMap> m = ReadRosMap(path);
      if (!m.ok()) return m.status();
      out.grid = std::move(m->grid);
      out.ros = m->meta;
      return out;
    }
    case MapFileFormat::kTextRows: {
      Result<Grid> g = ReadTextRows(path);
      if (!g.ok()) return g.status();
      out.grid = std::move(*g);
      return out;
    }
  }
  return Status::Internal("unknown map format");
}

// ---------------------------------------------------------------------------------------------
// Writers and file helpers

std::string FormatTextRows(const Grid& grid) {
  std::string out;
  out.reserve(std::size_t(grid.rows()) * (grid.cols() + 1));
  for (int r = 0; r < grid.rows(); ++r) {
    for (int c = 0; c < grid.cols(); ++c) out.push_back(grid.Blocked(r, c) ? '#' : '.');
    out.push_back('\n');
  }
  return out;
}

std::string FormatMovingAiMap(const Grid& grid) {
  std::string out = "type octile\nheight " + std::to_string(grid.rows()) + "\nwidth " +
                    std::to_string(grid.cols()) + "\nmap\n";
  for (int r = 0; r < grid.rows(); ++r) {
    for (int c = 0; c < grid.cols(); ++c) out.push_back(grid.Blocked(r, c) ? '@' : '.');
    out.push_back('\n');
  }
  return out;
}

Status WriteTextRows(const Grid& grid, const std::string& path) {
  return WriteWholeFile(path, FormatTextRows(grid));
}

Status WriteMovingAiMap(const Grid& grid, const std::string& path) {
  return WriteWholeFile(path, FormatMovingAiMap(grid));
}

Result<std::string> ReadWholeFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(path + ": cannot open file: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::InvalidArgument(path + ": read error");
  return ss.str();
}

Status WriteWholeFile(const std::string& path, const std::string& contents) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::InvalidArgument(path + ": cannot write file: " + std::strerror(errno));
  out << contents;
  out.close();
  if (!out) return Status::InvalidArgument(path + ": write error");
  return Status::Ok();
}

std::string DirName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return "";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string JoinPath(const std::string& folder, const std::string& relative) {
  if (relative.empty() || relative[0] == '/' || folder.empty()) return relative;
  if (folder.back() == '/') return folder + relative;
  return folder + "/" + relative;
}

}  // namespace rescueplan::client
