// ROS map_server maps: the YAML read with yaml-cpp (as map_server itself reads it, so flow or
// block style, quoting and comments behave the same), the PGM it names, and map_server's pixel
// rule (see map_formats.h).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <vector>

#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/client/io/text_util.h"

namespace rescueplan::client {
namespace {

using io_detail::At;
using io_detail::EndsWith;
using io_detail::ParseDouble;

// "name:LINE: " for a node (yaml-cpp counts lines from 0).
std::string Where(const std::string& name, const YAML::Node& node) {
  return At(name, node.Mark().line + 1);
}

// The scalar text of `node`, shortened for messages.
std::string Shown(const YAML::Node& node) {
  if (!node.IsScalar()) return node.IsSequence() ? "a list" : "a mapping";
  return "'" + node.Scalar().substr(0, 40) + "'";
}

Status Number(const std::string& name, const std::string& key, const YAML::Node& node,
              double* out) {
  if (!node.IsScalar() || !ParseDouble(node.Scalar(), out))
    return Status::InvalidArgument(Where(name, node) + "bad number for '" + key +
                                   "': " + Shown(node));
  return Status::Ok();
}

// origin: [x, y, yaw] in any YAML list style; yaw must be 0.
Status ReadOrigin(const std::string& name, const YAML::Node& node, RosMapMeta* meta) {
  if (!node.IsSequence())
    return Status::InvalidArgument(Where(name, node) + "origin must be a list [x, y, yaw], got " +
                                   Shown(node));
  std::vector<double> xs;
  for (const YAML::Node& item : node) {
    double v = 0;
    if (!item.IsScalar() || !ParseDouble(item.Scalar(), &v))
      return Status::InvalidArgument(Where(name, item) + "bad number in origin: " + Shown(item));
    xs.push_back(v);
  }
  if (xs.size() != 3)
    return Status::InvalidArgument(Where(name, node) +
                                   "origin must have 3 numbers [x, y, yaw], got " +
                                   std::to_string(xs.size()));
  meta->origin_x = xs[0];
  meta->origin_y = xs[1];
  meta->origin_yaw = xs[2];
  if (std::fabs(meta->origin_yaw) > 1e-12)
    return Status::InvalidArgument(Where(name, node) +
                                   "origin yaw must be 0 (rotated maps are "
                                   "not supported), got " +
                                   std::to_string(xs[2]));
  return Status::Ok();
}

Status ReadNegate(const std::string& name, const YAML::Node& node, RosMapMeta* meta) {
  const std::string v = node.IsScalar() ? node.Scalar() : "";
  if (v == "0" || v == "false" || v == "False") meta->negate = false;
  else if (v == "1" || v == "true" || v == "True") meta->negate = true;
  else
    return Status::InvalidArgument(Where(name, node) + "negate must be 0 or 1, got " + Shown(node));
  return Status::Ok();
}

Status ReadThreshold(const std::string& name, const std::string& key, const YAML::Node& node,
                     double* out) {
  if (Status s = Number(name, key, node, out); !s.ok()) return s;
  if (*out < 0 || *out > 1)
    return Status::InvalidArgument(Where(name, node) + key + " must be in [0, 1], got " +
                                   node.Scalar());
  return Status::Ok();
}

Status ReadMode(const std::string& name, const YAML::Node& node, RosMapMeta* meta) {
  const std::string v = node.IsScalar() ? node.Scalar() : "";
  if (v == "trinary") meta->mode = RosMapMode::kTrinary;
  else if (v == "scale") meta->mode = RosMapMode::kScale;
  else if (v == "raw") meta->mode = RosMapMode::kRaw;
  else
    return Status::InvalidArgument(Where(name, node) + "mode must be trinary, scale or raw, got " +
                                   Shown(node));
  return Status::Ok();
}

// One key of the top-level mapping; unknown keys are ignored, as map_server ignores them.
Status ReadKey(const std::string& name, const std::string& key, const YAML::Node& value,
               RosMapMeta* meta) {
  if (key == "image") {
    if (!value.IsScalar() || value.Scalar().empty())
      return Status::InvalidArgument(Where(name, value) + "'image' is empty");
    meta->image = value.Scalar();
  } else if (key == "resolution") {
    if (Status s = Number(name, key, value, &meta->resolution); !s.ok()) return s;
    if (!(meta->resolution > 0))
      return Status::InvalidArgument(Where(name, value) + "resolution must be > 0, got " +
                                     value.Scalar());
  } else if (key == "origin") {
    return ReadOrigin(name, value, meta);
  } else if (key == "negate") {
    return ReadNegate(name, value, meta);
  } else if (key == "occupied_thresh") {
    return ReadThreshold(name, key, value, &meta->occupied_thresh);
  } else if (key == "free_thresh") {
    return ReadThreshold(name, key, value, &meta->free_thresh);
  } else if (key == "mode") {
    return ReadMode(name, value, meta);
  }
  return Status::Ok();
}

// The document as a mapping; a syntax error names its line.
Result<YAML::Node> LoadMapping(const std::string& text, const std::string& name) {
  YAML::Node doc;
  try {
    doc = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument(At(name, e.mark.line + 1) + "not valid YAML (" + e.msg +
                                   "); expected 'key: value' lines");
  }
  if (!doc.IsMap())
    return Status::InvalidArgument(name +
                                   ": expected a mapping of 'key: value' lines (image, "
                                   "resolution, origin, ...)");
  return doc;
}

}  // namespace

Result<RosMapMeta> ParseRosYaml(const std::string& text, const std::string& name) {
  Result<YAML::Node> doc = LoadMapping(text, name);
  if (!doc.ok()) return doc.status();
  RosMapMeta meta;
  bool have_image = false, have_resolution = false, have_origin = false;
  for (const auto& entry : *doc) {
    if (!entry.first.IsScalar())
      return Status::InvalidArgument(Where(name, entry.first) + "expected 'key: value', got " +
                                     Shown(entry.first) + " as a key");
    const std::string key = entry.first.Scalar();
    if (Status s = ReadKey(name, key, entry.second, &meta); !s.ok()) return s;
    have_image = have_image || key == "image";
    have_resolution = have_resolution || key == "resolution";
    have_origin = have_origin || key == "origin";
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
}  // namespace rescueplan::client
