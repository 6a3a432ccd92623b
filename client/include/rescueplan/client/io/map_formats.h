// Map file readers and writers of the client, beyond the MovingAI reader in core/: ROS
// map_server YAML + PGM (P5 and P2), and plain text rows. Every reader returns a Grid (1 =
// blocked) or a kInvalidArgument status whose message starts with the file name and, where the
// problem sits on a line, its 1-based line number ("maps/a.yaml:3: ..."). No reader throws or
// crashes on bad input.
//
// ROS semantics follow map_server's image loader: image row 0 is the top of the map (the largest
// world y) and becomes grid row 0; `origin` is the pose of the lower-left corner of the image.
// The loader computes map_server's OccupancyGrid value per `mode` (trinary, scale, raw); the
// planner's cell is free only when that value is 0 (definitely free). Occupied, intermediate
// (scale) and unknown (-1) cells are all blocked: a rescue robot must not plan through a cell
// nobody has seen free. See docs/decisions.md.
//
// Thread-safety: pure functions.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/status.h"

namespace rescueplan::client {

enum class MapFileFormat {
  kMovingAi = 0,  // MovingAI ".map".
  kRosYaml = 1,   // ROS map_server ".yaml" + PGM image.
  kTextRows = 2,  // Plain text rows, '#' blocked, '.' free.
};

// ".map" -> kMovingAi, ".yaml"/".yml" -> kRosYaml, ".txt" -> kTextRows; kInvalidArgument
// naming the file otherwise.
Result<MapFileFormat> InferMapFormat(const std::string& path);

// A decoded PGM image (grayscale), values in [0, maxval], row 0 at the top.
struct PgmImage {
  int width = 0;
  int height = 0;
  int maxval = 255;
  std::vector<int> pixels;  // height * width, row-major.
};
// Parses P5 (binary, 1 or 2 bytes per sample) and P2 (plain). `name` prefixes error messages.
// (pgm.cpp; the YAML and ReadRosMap are in ros_yaml.cpp.)
Result<PgmImage> ParsePgm(const std::string& bytes, const std::string& name);

// map_server's three modes (ROS wiki map_server, section "Value Interpretation").
enum class RosMapMode {
  kTrinary = 0,  // occupied (100), free (0), unknown (-1).
  kScale = 1,    // occupied, free, and a graded value 1..99 in between.
  kRaw = 2,      // The pixel value itself is the OccupancyGrid value.
};

// What a map_server YAML says besides the image.
struct RosMapMeta {
  std::string image;      // Image path as written (relative to the YAML's folder).
  double resolution = 0;  // Metres per pixel, > 0.
  double origin_x = 0;    // Pose of the lower-left pixel's corner, metres.
  double origin_y = 0;
  double origin_yaw = 0;          // Radians; must be 0 (rotated maps are not supported).
  bool negate = false;            // Whether white/black free/occupied semantics are reversed.
  double occupied_thresh = 0.65;  // occ > this is occupied.
  double free_thresh = 0.196;     // occ < this is free.
  RosMapMode mode = RosMapMode::kTrinary;
};
// Parses the YAML mapping map_server reads, with yaml-cpp as map_server does: so block or flow
// style (`{image: m.pgm, ...}`, `origin: [x, y, yaw]` or a block list), quoted or plain scalars
// and `#` comments behave as they do for ROS. Unknown keys are ignored (map_server ignores them
// too); a syntax error, a missing `image`, `resolution` or `origin`, a bad number or a threshold
// outside [0, 1] is an error naming the line.
Result<RosMapMeta> ParseRosYaml(const std::string& text, const std::string& name);

// map_server's OccupancyGrid value (-1 unknown, 0 free, 1..100 occupied) of one pixel.
int RosOccupancyValue(int pixel, int maxval, const RosMapMeta& meta);

struct RosMap {
  RosMapMeta meta;
  Grid grid;  // Blocked unless the OccupancyGrid value is 0.
};
// Reads the YAML and the image it names (resolved against the YAML's folder).
Result<RosMap> ReadRosMap(const std::string& yaml_path);

// Text rows: one line per grid row, top first; '#', '@', 'O', 'T', 'W' blocked; '.', 'G', 'S'
// free. Blank lines and lines starting with ';' are skipped. All rows must be equally long.
Result<Grid> ParseTextRows(const std::string& text, const std::string& name);
Result<Grid> ReadTextRows(const std::string& path);

// One map file of any format, with the metadata a ROS YAML carries.
struct LoadedMap {
  Grid grid;
  MapFileFormat format = MapFileFormat::kMovingAi;
  std::optional<RosMapMeta> ros;  // Set for kRosYaml.
};
Result<LoadedMap> ReadMapFile(const std::string& path, MapFileFormat format);

// Writers used to commit scenario files. Text rows use '#' and '.'; MovingAI uses '@' and '.'
// with "type octile" headers. Both end every line with '\n'.
std::string FormatTextRows(const Grid& grid);
std::string FormatMovingAiMap(const Grid& grid);
Status WriteTextRows(const Grid& grid, const std::string& path);
Status WriteMovingAiMap(const Grid& grid, const std::string& path);

// File helpers shared by the client: whole-file read / write with errors naming the path.
Result<std::string> ReadWholeFile(const std::string& path);
Status WriteWholeFile(const std::string& path, const std::string& contents);
// The folder part of `path` ("" for a bare name), and `relative` resolved against `folder`
// (absolute paths are returned as they are).
std::string DirName(const std::string& path);
std::string JoinPath(const std::string& folder, const std::string& relative);

}  // namespace rescueplan::client
