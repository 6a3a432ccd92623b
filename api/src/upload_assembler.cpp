// Streamed hypothesis upload: row chunks, text rows / bytes / sparse cells, an optional fixed
// layer.
#include "rescueplan/api/upload_assembler.h"

#include <cmath>

#include "rescueplan/api/convert.h"
#include "rescueplan/api/safe_text.h"
#include "rescueplan/core/cell_text.h"

namespace rescueplan::api {

UploadAssembler::UploadAssembler(std::string session_id, SessionGeometry geometry,
                                 int max_hypotheses, std::int64_t max_bytes)
    : session_id_(std::move(session_id)),
      geometry_(geometry),
      max_hypotheses_(max_hypotheses),
      max_bytes_(max_bytes) {}

std::string UploadAssembler::HypothesisWhere(int index) const {
  std::string s = "hypothesis " + std::to_string(index);
  if (index < int(hypotheses_.size()) && !hypotheses_[std::size_t(index)].name.empty())
    s += " (" + Quoted(hypotheses_[std::size_t(index)].name) + ")";
  return s;
}

Status UploadAssembler::AddData(const google::protobuf::RepeatedPtrField<std::string>& rows,
                                const std::string& cells,
                                const google::protobuf::RepeatedPtrField<pb::Cell>& blocked,
                                Building* b, const std::string& where) {
  if (rows.size() > 0 && !cells.empty())
    return Status::InvalidArgument(where + ": a chunk carries rows or cells, not both");
  const bool dense = rows.size() > 0 || !cells.empty();
  if ((dense && b->sparse) || (blocked.size() > 0 && b->dense))
    return Status::InvalidArgument(where +
                                   ": mixes dense rows/cells with sparse blocked_cells; "
                                   "use one encoding per layer");
  const int cols = geometry_.cols;
  for (int k = 0; k < rows.size(); ++k) {
    const int r = b->rows_done;
    if (r >= geometry_.rows)
      return Status::InvalidArgument(where + ": more than " + std::to_string(geometry_.rows) +
                                     " rows (the session's height)");
    const std::string& row = rows[k];
    if (int(row.size()) != cols)
      return Status::InvalidArgument(where + ", row " + std::to_string(r) + ": " +
                                     std::to_string(row.size()) + " characters, expected " +
                                     std::to_string(cols) + " (cols)");
    for (int c = 0; c < cols; ++c) {
      const int v = CellCharValue(row[std::size_t(c)]);
      if (v < 0)
        return Status::InvalidArgument(where + ", row " + std::to_string(r) + ", col " +
                                       std::to_string(c) + ": unknown character " +
                                       Quoted(std::string_view(&row[std::size_t(c)], 1)) +
                                       " (use " + AcceptedCellChars() + ")");
      b->grid->SetBlocked(r, c, v == 1);
    }
    b->rows_done++;
    b->dense = true;
  }
  if (!cells.empty()) {
    if (cells.size() % std::size_t(cols) != 0)
      return Status::InvalidArgument(where + ": cells has " + std::to_string(cells.size()) +
                                     " bytes, not a whole number of rows of " +
                                     std::to_string(cols));
    const int n = int(cells.size() / std::size_t(cols));
    if (b->rows_done + n > geometry_.rows)
      return Status::InvalidArgument(where + ": cells bring the rows to " +
                                     std::to_string(b->rows_done + n) +
                                     ", more than the session's " + std::to_string(geometry_.rows));
    for (int k = 0; k < n; ++k)
      for (int c = 0; c < cols; ++c)
        b->grid->SetBlocked(b->rows_done + k, c, cells[std::size_t(k) * cols + c] != 0);
    b->rows_done += n;
    b->dense = true;
  }
  for (int k = 0; k < blocked.size(); ++k) {
    const pb::Cell& c = blocked[k];
    if (!b->grid->Inside(c.row(), c.col()))
      return Status::InvalidArgument(where + ", blocked_cells[" + std::to_string(k) + "] " +
                                     FormatCell(c.row(), c.col()) + " is outside the " +
                                     std::to_string(geometry_.rows) + " x " + std::to_string(cols) +
                                     " grid");
    b->grid->SetBlocked(c.row(), c.col(), true);
    b->sparse = true;
  }
  return Status::Ok();
}

Status UploadAssembler::Complete(const Building& b, const std::string& where) const {
  if (b.dense && b.rows_done != geometry_.rows)
    return Status::InvalidArgument(where + ": " + std::to_string(b.rows_done) +
                                   " rows received, the session has " +
                                   std::to_string(geometry_.rows));
  return Status::Ok();
}

std::int64_t UploadAssembler::GridBytesFor(const pb::UploadHypothesesRequest& m) const {
  const std::int64_t cells = std::int64_t(geometry_.rows) * geometry_.cols;
  if (m.has_hypothesis() && !m.hypothesis().continuation()) return cells;
  if (m.has_fixed_layer() && !m.fixed_layer().continuation()) return cells;
  return 0;
}

Status UploadAssembler::Add(const pb::UploadHypothesesRequest& m) {
  const int index = messages_++;
  const std::string msg = "upload message " + std::to_string(index) + " (0-based)";
  if (index == 0) {
    switch (m.mode()) {
      case pb::UPLOAD_MODE_UNSPECIFIED:
      case pb::UPLOAD_MODE_REPLACE: mode_ = pb::UPLOAD_MODE_REPLACE; break;
      case pb::UPLOAD_MODE_APPEND: mode_ = pb::UPLOAD_MODE_APPEND; break;
      default:
        return Status::InvalidArgument(msg + ": mode has unknown value " +
                                       std::to_string(int(m.mode())));
    }
    normalise_ = m.normalise_weights();
  } else {
    if (!m.session_id().empty() && m.session_id() != session_id_)
      return Status::InvalidArgument(msg + ": session_id " + Quoted(m.session_id()) +
                                     " differs from the stream's " + Quoted(session_id_));
    if (m.mode() != pb::UPLOAD_MODE_UNSPECIFIED && m.mode() != mode_)
      return Status::InvalidArgument(msg + ": mode differs from the first message's");
  }
  const std::int64_t cells = std::int64_t(geometry_.rows) * geometry_.cols;
  if (m.has_hypothesis()) {
    const pb::HypothesisChunk& h = m.hypothesis();
    if (!h.continuation()) {
      if (hypothesis_open_)
        if (Status s = Complete(current_, msg + ", " + HypothesisWhere(hypothesis_count() - 1));
            !s.ok())
          return s;
      fixed_open_ = false;
      if (hypothesis_count() >= max_hypotheses_)
        return Status::ResourceExhausted(msg + ": more than " + std::to_string(max_hypotheses_) +
                                         " hypotheses (the server's --max-hypotheses)");
      if ((std::int64_t(hypothesis_count()) + 2) * cells > max_bytes_)
        return Status::ResourceExhausted(msg + ": the upload would buffer more than " +
                                         std::to_string(max_bytes_) +
                                         " bytes of grids (--max-memory-bytes)");
      const std::string hyp_where = msg + ", hypothesis " + std::to_string(hypothesis_count());
      if (Status s = CheckName(h.name(), hyp_where + ": name"); !s.ok()) return s;
      if (!std::isfinite(h.weight()) || h.weight() <= 0 || h.weight() > kMaxWeight)
        return Status::InvalidArgument(
            hyp_where + (h.name().empty() ? "" : " (" + Quoted(h.name()) + ")") +
            ": weight must be finite and in (0, 1e+06], got " + std::to_string(h.weight()));
      Hypothesis hyp;
      hyp.name = h.name();
      hyp.weight = h.weight();
      hyp.grid = Grid(geometry_.rows, geometry_.cols);
      hypotheses_.push_back(std::move(hyp));
      current_ = Building{&hypotheses_.back().grid, 0, false, false};
      hypothesis_open_ = true;
    } else {
      if (!hypothesis_open_)
        return Status::InvalidArgument(msg +
                                       ": a continuation chunk with no hypothesis before it "
                                       "in this stream (set continuation = false to start one)");
      const Hypothesis& cur = hypotheses_.back();
      if (!h.name().empty() && h.name() != cur.name)
        return Status::InvalidArgument(msg + ": continuation chunk names " + Quoted(h.name()) +
                                       " but continues " + HypothesisWhere(hypothesis_count() - 1));
      if (h.weight() != 0 && h.weight() != cur.weight)
        return Status::InvalidArgument(msg + ": continuation chunk sets a different weight for " +
                                       HypothesisWhere(hypothesis_count() - 1));
    }
    const std::string where = msg + ", " + HypothesisWhere(hypothesis_count() - 1);
    if (Status s = AddData(h.rows(), h.cells(), h.blocked_cells(), &current_, where); !s.ok())
      return s;
  } else if (m.has_fixed_layer()) {
    const pb::FixedLayerChunk& f = m.fixed_layer();
    if (!f.continuation()) {
      if (fixed_started_)
        return Status::InvalidArgument(msg + ": a second fixed layer (only one per upload)");
      if (hypothesis_open_)
        if (Status s = Complete(current_, msg + ", " + HypothesisWhere(hypothesis_count() - 1));
            !s.ok())
          return s;
      hypothesis_open_ = false;
      fixed_grid_ = Grid(geometry_.rows, geometry_.cols);
      fixed_ = Building{&fixed_grid_, 0, false, false};
      fixed_started_ = true;
      fixed_open_ = true;
    } else if (!fixed_open_) {
      return Status::InvalidArgument(msg +
                                     ": a fixed_layer continuation chunk with no open fixed "
                                     "layer before it");
    }
    if (Status s = AddData(f.rows(), f.cells(), f.blocked_cells(), &fixed_, msg + ", fixed_layer");
        !s.ok())
      return s;
  }
  return Status::Ok();
}

Status UploadAssembler::Finish() {
  if (hypothesis_open_)
    if (Status s = Complete(current_, "end of upload, " + HypothesisWhere(hypothesis_count() - 1));
        !s.ok())
      return s;
  if (fixed_started_)
    if (Status s = Complete(fixed_, "end of upload, fixed_layer"); !s.ok()) return s;
  if (mode_ == pb::UPLOAD_MODE_REPLACE && hypotheses_.empty())
    return Status::InvalidArgument(
        "the upload carried no hypothesis (replace mode needs at least "
        "one)");
  if (mode_ == pb::UPLOAD_MODE_APPEND && hypotheses_.empty() && !fixed_started_)
    return Status::InvalidArgument("the upload carried no hypothesis and no fixed layer");
  return Status::Ok();
}

Status CheckUploadedCount(const UploadAssembler& upload, const SessionSnapshot& current,
                          const Limits& limits) {
  const bool append = upload.mode() == pb::UPLOAD_MODE_APPEND;
  const int existing = append && current.maps ? current.maps->size() : 0;
  const int total = existing + upload.hypothesis_count();
  if (total <= limits.max_hypotheses) return Status::Ok();
  return Status::ResourceExhausted(
      "the session would hold " + std::to_string(total) + " hypotheses (" +
      std::to_string(existing) + " + " + std::to_string(upload.hypothesis_count()) +
      " uploaded), above the server's limit of " + std::to_string(limits.max_hypotheses) +
      " (--max-hypotheses); the session is unchanged");
}

Result<MapSet> BuildUploadedMapSet(UploadAssembler& upload, const SessionSnapshot& current,
                                   const Limits& limits) {
  const bool append = upload.mode() == pb::UPLOAD_MODE_APPEND;
  MapSetInput in;
  in.rows = current.geometry.rows;
  in.cols = current.geometry.cols;
  in.resolution = current.geometry.resolution;
  in.origin_x = current.geometry.origin_x;
  in.origin_y = current.geometry.origin_y;
  in.normalise_weights = upload.normalise_weights();
  if (Status s = CheckUploadedCount(upload, current, limits); !s.ok()) return s;
  int existing = 0;
  if (append && current.maps) {
    in.hypotheses = current.maps->hypotheses();  // Their grids already hold the old fixed layer.
    existing = int(in.hypotheses.size());
  }
  // Moved, not copied: the upload's buffers become the new map set's (one copy of each grid).
  for (Hypothesis& h : upload.hypotheses()) in.hypotheses.push_back(std::move(h));
  if (upload.has_fixed_layer()) in.fixed_layer = upload.fixed_layer();
  if (append && current.maps) {
    // The session's fixed obstacles stay fixed: OR them into the appended hypotheses too (the old
    // ones hold them already), so fixed_cells never drops because of an append.
    const Grid& old_fixed = current.maps->fixed();
    if (in.fixed_layer.size() == 0) in.fixed_layer = Grid(in.rows, in.cols);
    for (std::size_t i = 0; i < old_fixed.size(); ++i)
      if (old_fixed.Blocked(int(i))) in.fixed_layer.SetBlocked(int(i), true);
  }
  Result<MapSet> maps = MapSet::Create(std::move(in));
  if (!maps.ok()) {
    std::string msg = maps.status().message();
    if (existing > 0)
      msg += " (append mode: hypotheses 0.." + std::to_string(existing - 1) +
             " are the session's, uploaded ones follow)";
    return Status(maps.status().code(), msg + "; the session is unchanged");
  }
  return maps;
}

}  // namespace rescueplan::api
