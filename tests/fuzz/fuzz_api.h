// Shared helpers of the libFuzzer targets in this folder, and THE one place naming the project
// headers they call (the API conversions, the upload assembler, the client's readers): when those
// move between libraries, update the includes and the namespace aliases here and the link lists
// in CMakeLists.txt, nothing else.
//
// Thread-safety: libFuzzer calls each target from one thread; these helpers keep no shared state
// beyond what a target builds once in its own statics.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include <google/protobuf/io/coded_stream.h>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/core/stop.h"

// --- Project headers under test (update here when they move) -------------------------------
#include "rescueplan/client/io/manifest.h"     // client io: ParseManifestJson, ManifestQueries
#include "rescueplan/client/io/map_formats.h"  // client io: ParsePgm, ParseRosYaml, ReadRosMap
#include "rescueplan/api/convert.h"            // API: To* conversions and Fill* responses
#include "rescueplan/api/upload_assembler.h"   // API: UploadAssembler

namespace rescueplan::fuzz {

namespace api = ::rescueplan::api;    // ToPlanRequest, ToSessionGeometry, UploadAssembler, ...
namespace io = ::rescueplan::client;  // The map and manifest readers.
namespace pb = ::rescueplan::v1;

// The fuzz input as a string (the readers take std::string).
inline std::string AsString(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Where targets that must go through files write them: /dev/shm (memory) when there is one, as
// rewriting a file on a journaling disk many thousand times a second is slow, else /tmp.
inline std::string ScratchRoot() { return access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp"; }

// A fresh folder under ScratchRoot() for this process, removed when the process exits normally
// (libFuzzer exits normally at -max_total_time; after a crash it is left for inspection).
inline std::string MakeScratchDir(const std::string& tag) {
  static std::vector<std::string> made;
  std::string pattern = ScratchRoot() + "/rescueplan-fuzz-" + tag + ".XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) std::abort();
  if (made.empty())
    std::atexit([] {
      for (const std::string& d : made) std::filesystem::remove_all(d);
    });
  made.push_back(pattern);
  return pattern;
}

inline void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// Splits at the first NUL byte: {before, after}; without one, both parts are the whole input.
inline std::pair<std::string, std::string> SplitAtNul(const std::string& s) {
  const std::size_t at = s.find('\0');
  if (at == std::string::npos) return {s, s};
  return {s.substr(0, at), s.substr(at + 1)};
}

// Parses `data` as a stream of length-delimited messages (varint byte count, then the bytes; the
// format protobuf's delimited writers use). Stops at the first message that does not parse or at
// `max_messages`; returns what parsed before.
template <typename Message>
std::vector<Message> ParseDelimited(const std::uint8_t* data, std::size_t size, int max_messages) {
  std::vector<Message> out;
  google::protobuf::io::CodedInputStream in(data, int(size));
  while (int(out.size()) < max_messages) {
    std::uint32_t length = 0;
    if (!in.ReadVarint32(&length)) break;
    const auto limit = in.PushLimit(int(length));
    Message m;
    if (!m.ParseFromCodedStream(&in) || !in.ConsumedEntireMessage()) break;
    in.PopLimit(limit);
    out.push_back(std::move(m));
  }
  return out;
}

// A stop check that stops after `polls` polls (the searches poll every kStopPollInterval
// expansions), so every run is bounded in work and deterministic, unlike a deadline.
inline StopCheck StopAfterPolls(int polls) {
  auto left = std::make_shared<int>(polls);
  return [left]() {
    if (--*left < 0) return Status::DeadlineExceeded("fuzz work budget used up");
    return Status::Ok();
  };
}

// A small map set (rows x cols, three hypotheses that differ in a wall's gap, a fixed border
// pillar) for the conversions and plans to run against.
inline MapSet SmallMapSet(int rows, int cols) {
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.resolution = 0.5;
  in.origin_x = -2.0;
  in.origin_y = 3.0;
  for (int k = 0; k < 3; ++k) {
    Hypothesis h;
    h.name = "map" + std::to_string(k + 1);
    h.weight = k == 0 ? 0.5 : 0.25;
    h.grid = Grid(rows, cols);
    for (int r = 0; r < rows; ++r)
      if (r != (k + 1) * rows / 4) h.grid.SetBlocked(r, cols / 2, true);
    in.hypotheses.push_back(std::move(h));
  }
  in.fixed_layer = Grid(rows, cols);
  in.fixed_layer.SetBlocked(0, 0, true);
  return std::move(MapSet::Create(std::move(in))).value();
}

}  // namespace rescueplan::fuzz

// Fails the run (libFuzzer records the input) when an invariant of a successful parse breaks.
#define FUZZ_CHECK(cond)                                                                 \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "%s:%d: FUZZ_CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                      \
    }                                                                                    \
  } while (false)
