// UploadAssembler: collects one UploadHypotheses stream into core hypotheses, message by message,
// validating as it goes so a bad row fails the stream at once. Nothing touches the session here:
// BuildUploadedMapSet makes the new map set from the finished assembly and the session's current
// one, and the server's store swaps it in only when the whole stream was valid (atomic upload).
//
// Errors are kInvalidArgument (kResourceExhausted for limits) naming the 0-based stream message,
// the hypothesis (0-based index in this upload and name), the row and the field.
//
// Thread-safety: one assembler per stream, used by one reaction at a time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"
#include "rescueplan/api/limits.h"
#include "rescueplan/api/session.h"
#include "rescueplan/v1/planner.pb.h"

namespace rescueplan::api {

class UploadAssembler {
 public:
  // `max_hypotheses`: most hypotheses in this upload; `max_bytes`: most grid bytes it may buffer.
  UploadAssembler(std::string session_id, SessionGeometry geometry, int max_hypotheses,
                  std::int64_t max_bytes);
  // Holds pointers into itself (Building::grid), so it stays where it was built.
  UploadAssembler(const UploadAssembler&) = delete;
  UploadAssembler& operator=(const UploadAssembler&) = delete;

  // Bytes of grid buffer that Add(message) would allocate: one grid when the message starts a
  // hypothesis or the fixed layer, else 0. The server charges them to its budget before Add.
  std::int64_t GridBytesFor(const ::rescueplan::v1::UploadHypothesesRequest& message) const;
  // Consumes the next stream message (the first one included; its header fields are read here).
  Status Add(const ::rescueplan::v1::UploadHypothesesRequest& message);

  // Checks the last hypothesis / fixed layer is complete. Call once at the end of the stream.
  Status Finish();

  ::rescueplan::v1::UploadMode mode() const { return mode_; }  // Never UNSPECIFIED.
  bool normalise_weights() const { return normalise_; }
  int messages() const { return messages_; }
  int hypothesis_count() const { return int(hypotheses_.size()); }
  std::vector<Hypothesis>& hypotheses() { return hypotheses_; }
  bool has_fixed_layer() const { return fixed_started_; }
  Grid& fixed_layer() { return fixed_grid_; }

 private:
  // A layer under construction: dense rows arrive top to bottom, or sparse cells anywhere.
  struct Building {
    Grid* grid = nullptr;  // Where the data goes (the hypothesis' own grid, or fixed_grid_).
    int rows_done = 0;
    bool dense = false;
    bool sparse = false;
  };
  Status AddData(const google::protobuf::RepeatedPtrField<std::string>& rows,
                 const std::string& cells,
                 const google::protobuf::RepeatedPtrField<::rescueplan::v1::Cell>& blocked,
                 Building* b, const std::string& where);
  Status Complete(const Building& b, const std::string& where) const;
  std::string HypothesisWhere(int index) const;

  const std::string session_id_;
  const SessionGeometry geometry_;
  const int max_hypotheses_;
  const std::int64_t max_bytes_;
  ::rescueplan::v1::UploadMode mode_ = ::rescueplan::v1::UPLOAD_MODE_REPLACE;
  bool normalise_ = false;
  int messages_ = 0;
  std::vector<Hypothesis> hypotheses_;
  Building current_;  // Data of hypotheses_.back() while it is open.
  bool hypothesis_open_ = false;
  Building fixed_;
  Grid fixed_grid_;
  bool fixed_started_ = false;
  bool fixed_open_ = false;
};

// The map set a finished upload gives the session whose current state is `current`: the uploaded
// hypotheses (after the session's own in append mode), the fixed layer OR-ed in (in append mode
// the session's fixed obstacles too, so they stay fixed). The uploaded grids are moved into the
// result (one copy of each grid in memory), so once past the hypothesis-limit check the upload's
// hypotheses are consumed: call it once per upload. Errors
// (kResourceExhausted past max_hypotheses, the core's MapSet::Create errors) end with "the
// session is unchanged". Pure: runs on a worker, inside the store's Update.
// kResourceExhausted (naming --max-hypotheses) when the session would hold more hypotheses than
// the limits allow after this upload. BuildUploadedMapSet checks it first.
Status CheckUploadedCount(const UploadAssembler& upload, const SessionSnapshot& current,
                          const Limits& limits);
Result<MapSet> BuildUploadedMapSet(UploadAssembler& upload, const SessionSnapshot& current,
                                   const Limits& limits);

}  // namespace rescueplan::api
