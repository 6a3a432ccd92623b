// ROS map_server YAML + PGM and plain text rows (see map_formats.h for the semantics).
#include "io/map_formats.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "rescueplan/core/movingai.h"

namespace rescueplan::client {
namespace {

std::string At(const std::string& name, int line) { return name + ":" + std::to_string(line) + ": "; }

bool EndsWith(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    char a = s[s.size() - suffix.size() + i];
    if (a >= 'A' && a <= 'Z') a = char(a - 'A' + 'a');
    if (a != suffix[i]) return false;
  }
  return true;
}

std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '\n')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '\n')) --e;
  return s.substr(b, e - b);
}

// Strict number parsing: the whole token must be a finite number.
bool ParseDouble(const std::string& text, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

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

// Removes a YAML comment (a '#' outside quotes, at the start or after whitespace).
std::string StripYamlComment(const std::string& line) {
  char quote = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return line.substr(0, i);
    }
  }
  return line;
}

std::string Unquote(const std::string& v) {
  if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front())
    return v.substr(1, v.size() - 2);
  return v;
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

const char* MapFileFormatName(MapFileFormat f) {
  switch (f) {
    case MapFileFormat::kMovingAi: return "movingai";
    case MapFileFormat::kRosYaml: return "ros_yaml";
    case MapFileFormat::kTextRows: return "text_rows";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// PGM

Result<PgmImage> ParsePgm(const std::string& bytes, const std::string& name) {
  std::size_t pos = 0;
  int line = 1;
  // Reads the next header token, skipping whitespace and '#' comments, and notes its line.
  auto next_token = [&](std::string* token, int* token_line) {
    for (;;) {
      while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos]))) {
        if (bytes[pos] == '\n') ++line;
        ++pos;
      }
      if (pos < bytes.size() && bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
        continue;
      }
      break;
    }
    token->clear();
    *token_line = line;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos])) &&
           bytes[pos] != '#')
      token->push_back(bytes[pos++]);
    return !token->empty();
  };
  auto header_int = [&](const char* what, int lo, int hi, int* out) -> Status {
    std::string tok;
    int tl = 0;
    if (!next_token(&tok, &tl))
      return Status::InvalidArgument(At(name, tl) + "truncated PGM header: missing " + what);
    double v = 0;
    if (!ParseDouble(tok, &v) || v != std::floor(v) || v < lo || v > hi)
      return Status::InvalidArgument(At(name, tl) + "bad PGM " + what + " '" + tok +
                                     "' (expected an integer in " + std::to_string(lo) + ".." +
                                     std::to_string(hi) + ")");
    *out = int(v);
    return Status::Ok();
  };

  std::string magic;
  int magic_line = 0;
  if (!next_token(&magic, &magic_line) || (magic != "P5" && magic != "P2"))
    return Status::InvalidArgument(At(name, magic_line == 0 ? 1 : magic_line) +
                                   "not a grayscale PGM image (expected magic P5 or P2, got '" +
                                   magic.substr(0, 8) + "')");
  PgmImage img;
  // 65536 x 65536 would already be far beyond what a session can hold; the bound keeps
  // width * height inside int.
  constexpr int kMaxSide = 1 << 15;
  if (Status s = header_int("width", 1, kMaxSide, &img.width); !s.ok()) return s;
  if (Status s = header_int("height", 1, kMaxSide, &img.height); !s.ok()) return s;
  if (Status s = header_int("maxval", 1, 65535, &img.maxval); !s.ok()) return s;
  const std::size_t count = std::size_t(img.width) * img.height;

  if (magic == "P5") {
    // Exactly one whitespace byte separates maxval from the raster.
    if (pos >= bytes.size())
      return Status::InvalidArgument(At(name, line) + "truncated PGM: no pixel data after header");
    ++pos;
    const std::size_t bps = img.maxval < 256 ? 1 : 2;
    const std::size_t need = count * bps;
    const std::size_t have = bytes.size() - pos;
    if (have < need)
      return Status::InvalidArgument(At(name, line) + "truncated PGM: " + std::to_string(img.width) +
                                     " x " + std::to_string(img.height) + " image needs " +
                                     std::to_string(need) + " bytes of pixel data, found " +
                                     std::to_string(have));
    if (have > need)
      return Status::InvalidArgument(At(name, line) + "PGM has " + std::to_string(have - need) +
                                     " bytes after the " + std::to_string(img.width) + " x " +
                                     std::to_string(img.height) +
                                     " pixel data (wrong size in header?)");
    img.pixels.resize(count);  // Only now: a short file must not make a huge image (fuzzing).
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + pos);
    for (std::size_t i = 0; i < count; ++i) {
      const int v = bps == 1 ? p[i] : (p[2 * i] << 8) | p[2 * i + 1];
      if (v > img.maxval) {
        return Status::InvalidArgument(At(name, line) + "PGM pixel " + std::to_string(i) + " (row " +
                                       std::to_string(i / img.width) + ", col " +
                                       std::to_string(i % img.width) + ") is " +
                                       std::to_string(v) + ", above maxval " +
                                       std::to_string(img.maxval));
      }
      img.pixels[i] = v;
    }
    return img;
  }
  // P2: whitespace-separated decimal samples, so at least 2 * count - 1 bytes. Checked before the
  // image is allocated: a header alone must not make a huge image (found by fuzzing).
  if (bytes.size() - pos < 2 * count - 1)
    return Status::InvalidArgument(At(name, line) + "truncated PGM: " + std::to_string(img.width) +
                                   " x " + std::to_string(img.height) + " image needs " +
                                   std::to_string(count) + " pixel values, but only " +
                                   std::to_string(bytes.size() - pos) + " bytes follow the header");
  img.pixels.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::string tok;
    int tl = 0;
    if (!next_token(&tok, &tl))
      return Status::InvalidArgument(At(name, tl) + "truncated PGM: expected " +
                                     std::to_string(count) + " pixel values, found " +
                                     std::to_string(i));
    double v = 0;
    if (!ParseDouble(tok, &v) || v != std::floor(v) || v < 0 || v > img.maxval)
      return Status::InvalidArgument(At(name, tl) + "bad PGM pixel value '" + tok.substr(0, 16) +
                                     "' (expected an integer in 0.." +
                                     std::to_string(img.maxval) + ")");
    img.pixels[i] = int(v);
  }
  std::string extra;
  int el = 0;
  if (next_token(&extra, &el))
    return Status::InvalidArgument(At(name, el) + "PGM has more than the " +
                                   std::to_string(count) + " pixel values its header announces");
  return img;
}

// ---------------------------------------------------------------------------------------------
// ROS map_server YAML

Result<RosMapMeta> ParseRosYaml(const std::string& text, const std::string& name) {
  RosMapMeta meta;
  bool have_image = false, have_resolution = false, have_origin = false;
  const std::vector<std::string> lines = SplitLines(text);
  for (std::size_t li = 0; li < lines.size(); ++li) {
    const int ln = int(li) + 1;
    const std::string line = Trim(StripYamlComment(lines[li]));
    if (line.empty() || line == "---" || line == "...") continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos || colon == 0)
      return Status::InvalidArgument(At(name, ln) + "expected 'key: value', got '" +
                                     line.substr(0, 40) + "'");
    const std::string key = Unquote(Trim(line.substr(0, colon)));
    const std::string value = Trim(line.substr(colon + 1));
    auto number = [&](double* out) -> Status {
      if (!ParseDouble(Unquote(value), out))
        return Status::InvalidArgument(At(name, ln) + "bad number for '" + key + "': '" +
                                       value.substr(0, 40) + "'");
      return Status::Ok();
    };
    if (key == "image") {
      meta.image = Unquote(value);
      if (meta.image.empty()) return Status::InvalidArgument(At(name, ln) + "'image' is empty");
      have_image = true;
    } else if (key == "resolution") {
      if (Status s = number(&meta.resolution); !s.ok()) return s;
      if (!(meta.resolution > 0))
        return Status::InvalidArgument(At(name, ln) + "resolution must be > 0, got " + value);
      have_resolution = true;
    } else if (key == "origin") {
      if (value.size() < 2 || value.front() != '[' || value.back() != ']')
        return Status::InvalidArgument(At(name, ln) + "origin must be a list [x, y, yaw], got '" +
                                       value.substr(0, 40) + "'");
      std::vector<double> xs;
      std::stringstream ss(value.substr(1, value.size() - 2));
      std::string item;
      while (std::getline(ss, item, ',')) {
        double v = 0;
        if (!ParseDouble(Trim(item), &v))
          return Status::InvalidArgument(At(name, ln) + "bad number in origin: '" +
                                         Trim(item).substr(0, 40) + "'");
        xs.push_back(v);
      }
      if (xs.size() != 3)
        return Status::InvalidArgument(At(name, ln) + "origin must have 3 numbers [x, y, yaw], got " +
                                       std::to_string(xs.size()));
      meta.origin_x = xs[0];
      meta.origin_y = xs[1];
      meta.origin_yaw = xs[2];
      if (std::fabs(meta.origin_yaw) > 1e-12)
        return Status::InvalidArgument(At(name, ln) + "origin yaw must be 0 (rotated maps are not "
                                       "supported), got " + Trim(value));
      have_origin = true;
    } else if (key == "negate") {
      const std::string v = Unquote(value);
      if (v == "0" || v == "false" || v == "False") meta.negate = false;
      else if (v == "1" || v == "true" || v == "True") meta.negate = true;
      else return Status::InvalidArgument(At(name, ln) + "negate must be 0 or 1, got '" + v + "'");
    } else if (key == "occupied_thresh" || key == "free_thresh") {
      double v = 0;
      if (Status s = number(&v); !s.ok()) return s;
      if (v < 0 || v > 1)
        return Status::InvalidArgument(At(name, ln) + key + " must be in [0, 1], got " + value);
      (key == "occupied_thresh" ? meta.occupied_thresh : meta.free_thresh) = v;
    } else if (key == "mode") {
      const std::string v = Unquote(value);
      if (v == "trinary") meta.mode = RosMapMode::kTrinary;
      else if (v == "scale") meta.mode = RosMapMode::kScale;
      else if (v == "raw") meta.mode = RosMapMode::kRaw;
      else return Status::InvalidArgument(At(name, ln) + "mode must be trinary, scale or raw, got '" +
                                          v + "'");
    }
    // Other keys (e.g. nav2's extra fields) are ignored, as map_server does.
  }
  if (!have_image) return Status::InvalidArgument(name + ": missing 'image'");
  if (!have_resolution) return Status::InvalidArgument(name + ": missing 'resolution'");
  if (!have_origin) return Status::InvalidArgument(name + ": missing 'origin'");
  if (meta.free_thresh > meta.occupied_thresh)
    return Status::InvalidArgument(name + ": free_thresh " + std::to_string(meta.free_thresh) +
                                   " is above occupied_thresh " +
                                   std::to_string(meta.occupied_thresh));
  return meta;
}

int RosOccupancyValue(int pixel, int maxval, const RosMapMeta& meta) {
  // map_server: the colour is pixel/maxval of full scale; negate flips it. In raw mode the
  // (negated) value is the OccupancyGrid value; -1 is written as 255 in an 8-bit image.
  double colour = double(pixel) / maxval * 255.0;
  if (meta.negate) colour = 255.0 - colour;
  if (meta.mode == RosMapMode::kRaw) {
    const int v = int(std::lround(colour));
    return v > 100 ? -1 : v;
  }
  const double occ = (255.0 - colour) / 255.0;
  if (occ > meta.occupied_thresh) return 100;
  if (occ < meta.free_thresh) return 0;
  if (meta.mode == RosMapMode::kTrinary) return -1;
  // Scale: a graded value strictly between free and occupied.
  const double ratio = (occ - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh);
  return 1 + int(98 * ratio);
}

Result<RosMap> ReadRosMap(const std::string& yaml_path) {
  Result<std::string> text = ReadWholeFile(yaml_path);
  if (!text.ok()) return text.status();
  Result<RosMapMeta> meta = ParseRosYaml(*text, yaml_path);
  if (!meta.ok()) return meta.status();
  const std::string image_path = JoinPath(DirName(yaml_path), meta->image);
  if (!EndsWith(image_path, ".pgm"))
    return Status::InvalidArgument(yaml_path + ": image '" + meta->image +
                                   "' is not a .pgm file (only PGM images, P5 or P2, are read)");
  Result<std::string> bytes = ReadWholeFile(image_path);
  if (!bytes.ok())
    return Status(bytes.status().code(), yaml_path + ": image: " + bytes.status().message());
  Result<PgmImage> img = ParsePgm(*bytes, image_path);
  if (!img.ok()) return img.status();
  RosMap map;
  map.meta = *meta;
  map.grid = Grid(img->height, img->width);
  // Image row 0 is the top of the map (largest world y), which is also our row 0.
  for (int r = 0; r < img->height; ++r)
    for (int c = 0; c < img->width; ++c)
      map.grid.SetBlocked(r, c,
                          RosOccupancyValue(img->pixels[std::size_t(r) * img->width + c],
                                            img->maxval, map.meta) != 0);
  return map;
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
      bool blocked;
      if (ch == '.' || ch == 'G' || ch == 'S') blocked = false;
      else if (ch == '#' || ch == '@' || ch == 'O' || ch == 'T' || ch == 'W') blocked = true;
      else
        return Status::InvalidArgument(At(name, row_line[r]) + "unknown character '" +
                                       std::string(1, ch) + "' at column " + std::to_string(c) +
                                       " (free: . G S; blocked: # @ O T W)");
      grid.SetBlocked(int(r), int(c), blocked);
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
