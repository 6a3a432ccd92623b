// The manifest (proto/rescueplan/v1/manifest.proto) on disk: a JSON file parsed with protobuf's
// JSON parser, listing a map set's hypotheses (weight + map file each) and its queries.
// LoadManifest reads the manifest and every map file it names into a core MapSetInput, so one
// call gives what upload streams to the server and what --local plans on.
//
// Rules (see also docs/decisions.md): map file paths are relative to the manifest's folder;
// rows/cols/resolution/origin left unset are taken from the map files; every map must have the
// same size; a ROS YAML map's resolution and origin must agree with the manifest's (or, when the
// manifest leaves them unset, with the other ROS maps). The weights are checked later by
// MapSet::Create, with the manifest's normalise_weights.
//
// Thread-safety: pure functions.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rescueplan/core/grid.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/v1/manifest.pb.h"

namespace rescueplan::client {

// One query of a manifest, in core terms.
struct ManifestQueryInput {
  std::string name;
  Cell start;
  Cell goal;
  std::optional<double> gamma;  // Unset: the planner's default.
};

struct LoadedManifest {
  std::string path;                   // The manifest file as given.
  rescueplan::v1::Manifest manifest;  // As parsed.
  MapSetInput input;                  // Hypotheses with their grids, ready for MapSet::Create.
  std::vector<ManifestQueryInput> queries;  // In file order.
};

// Parses manifest JSON text (no files read). `name` prefixes error messages.
Result<rescueplan::v1::Manifest> ParseManifestJson(const std::string& json,
                                                   const std::string& name);

// Reads and parses the manifest at `path` and every map file it names. Errors are
// kInvalidArgument (kNotFound for a missing file) starting with the file at fault and, where
// known, its line: "scenarios/base/manifest.json:7: hypothesis 2 (\"map3\"): ...".
Result<LoadedManifest> LoadManifest(const std::string& path);

// Builds the map set input from an already parsed manifest, reading map files relative to
// `base_dir` ("" = current folder). `manifest_name` (and `json`, when non-empty, to find lines)
// are used in error messages. The upload subcommand uses it for --map/--weight too.
Result<MapSetInput> BuildMapSetInput(const rescueplan::v1::Manifest& manifest,
                                     const std::string& base_dir, const std::string& manifest_name,
                                     const std::string& json = "");

// Converts the manifest's queries (checks that start and goal are inside rows x cols).
Result<std::vector<ManifestQueryInput>> ManifestQueries(const rescueplan::v1::Manifest& manifest,
                                                        int rows, int cols,
                                                        const std::string& manifest_name);

// Writes `manifest` as pretty protobuf JSON (proto field names, snake_case), ending in '\n'.
std::string FormatManifestJson(const rescueplan::v1::Manifest& manifest);
Status WriteManifest(const rescueplan::v1::Manifest& manifest, const std::string& path);

}  // namespace rescueplan::client
