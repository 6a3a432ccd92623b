// PGM images (P5 binary, P2 plain) for ROS maps (see map_formats.h). Read in three phases: the
// header (magic, width, height, maxval, with '#' comments), then the P5 or the P2 raster.
#include <cctype>
#include <cmath>

#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/client/io/text_util.h"

namespace rescueplan::client {
namespace {

using io_detail::At;
using io_detail::ParseDouble;

// 65536 x 65536 would already be far beyond what a session can hold; the bound keeps
// width * height inside int.
constexpr int kMaxSide = 1 << 15;

// Walks the bytes of one PGM file: header tokens (whitespace and '#' comments skipped) and the
// line each was on, for error messages.
class PgmCursor {
 public:
  PgmCursor(const std::string& bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  // The next token; false at the end. *token_line is the line it starts on.
  bool NextToken(std::string* token, int* token_line) {
    SkipSpaceAndComments();
    token->clear();
    *token_line = line_;
    while (pos_ < bytes_.size() && !IsSpace(bytes_[pos_]) && bytes_[pos_] != '#')
      token->push_back(bytes_[pos_++]);
    return !token->empty();
  }

  // The next token as an integer in lo..hi; `what` names it in errors.
  Status HeaderInt(const char* what, int lo, int hi, int* out) {
    std::string tok;
    int tl = 0;
    if (!NextToken(&tok, &tl))
      return Status::InvalidArgument(At(name_, tl) + "truncated PGM header: missing " + what);
    double v = 0;
    if (!ParseDouble(tok, &v) || v != std::floor(v) || v < lo || v > hi)
      return Status::InvalidArgument(At(name_, tl) + "bad PGM " + what + " '" + tok +
                                     "' (expected an integer in " + std::to_string(lo) + ".." +
                                     std::to_string(hi) + ")");
    *out = int(v);
    return Status::Ok();
  }

  const std::string& bytes() const { return bytes_; }
  const std::string& name() const { return name_; }
  std::size_t pos() const { return pos_; }
  void Skip(std::size_t n) { pos_ += n; }
  int line() const { return line_; }

 private:
  static bool IsSpace(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }
  void SkipSpaceAndComments() {
    for (;;) {
      while (pos_ < bytes_.size() && IsSpace(bytes_[pos_])) {
        if (bytes_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (pos_ >= bytes_.size() || bytes_[pos_] != '#') return;
      while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
    }
  }

  const std::string& bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// Phase 1: magic, width, height, maxval. *binary says P5.
Status ReadHeader(PgmCursor* in, PgmImage* img, bool* binary) {
  std::string magic;
  int magic_line = 0;
  if (!in->NextToken(&magic, &magic_line) || (magic != "P5" && magic != "P2"))
    return Status::InvalidArgument(At(in->name(), magic_line == 0 ? 1 : magic_line) +
                                   "not a grayscale PGM image (expected magic P5 or P2, got '" +
                                   magic.substr(0, 8) + "')");
  *binary = magic == "P5";
  if (Status s = in->HeaderInt("width", 1, kMaxSide, &img->width); !s.ok()) return s;
  if (Status s = in->HeaderInt("height", 1, kMaxSide, &img->height); !s.ok()) return s;
  if (Status s = in->HeaderInt("maxval", 1, 65535, &img->maxval); !s.ok()) return s;
  // The pixels are allocated by the raster readers only once the data is known to be there: a
  // header alone must not make a huge image (found by fuzzing).
  return Status::Ok();
}

// Phase 2a: the P5 raster, 1 or 2 big-endian bytes per sample, exactly as many as announced.
Status ReadP5Raster(PgmCursor* in, PgmImage* img) {
  const std::string& name = in->name();
  const int line = in->line();
  // Exactly one whitespace byte separates maxval from the raster.
  if (in->pos() >= in->bytes().size())
    return Status::InvalidArgument(At(name, line) + "truncated PGM: no pixel data after header");
  in->Skip(1);
  const std::size_t count = std::size_t(img->width) * img->height;
  const std::size_t bps = img->maxval < 256 ? 1 : 2;
  const std::size_t need = count * bps;
  const std::size_t have = in->bytes().size() - in->pos();
  const std::string size = std::to_string(img->width) + " x " + std::to_string(img->height);
  if (have < need)
    return Status::InvalidArgument(At(name, line) + "truncated PGM: " + size + " image needs " +
                                   std::to_string(need) + " bytes of pixel data, found " +
                                   std::to_string(have));
  if (have > need)
    return Status::InvalidArgument(At(name, line) + "PGM has " + std::to_string(have - need) +
                                   " bytes after the " + size +
                                   " pixel data (wrong size in header?)");
  img->pixels.resize(count);
  const auto* p = reinterpret_cast<const unsigned char*>(in->bytes().data() + in->pos());
  for (std::size_t i = 0; i < count; ++i) {
    const int v = bps == 1 ? p[i] : (p[2 * i] << 8) | p[2 * i + 1];
    if (v > img->maxval)
      return Status::InvalidArgument(At(name, line) + "PGM pixel " + std::to_string(i) + " (row " +
                                     std::to_string(i / img->width) + ", col " +
                                     std::to_string(i % img->width) + ") is " + std::to_string(v) +
                                     ", above maxval " + std::to_string(img->maxval));
    img->pixels[i] = v;
  }
  return Status::Ok();
}

// Phase 2b: the P2 raster, whitespace-separated decimal samples, exactly as many as announced.
Status ReadP2Raster(PgmCursor* in, PgmImage* img) {
  const std::string& name = in->name();
  const std::size_t count = std::size_t(img->width) * img->height;
  // Whitespace-separated samples take at least 2 * count - 1 bytes; checked before allocating.
  const std::size_t have = in->bytes().size() - in->pos();
  if (have < 2 * count - 1)
    return Status::InvalidArgument(
        At(name, in->line()) + "truncated PGM: " + std::to_string(img->width) + " x " +
        std::to_string(img->height) + " image needs " + std::to_string(count) +
        " pixel values, but only " + std::to_string(have) + " bytes follow the header");
  img->pixels.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::string tok;
    int tl = 0;
    if (!in->NextToken(&tok, &tl))
      return Status::InvalidArgument(At(name, tl) + "truncated PGM: expected " +
                                     std::to_string(count) + " pixel values, found " +
                                     std::to_string(i));
    double v = 0;
    if (!ParseDouble(tok, &v) || v != std::floor(v) || v < 0 || v > img->maxval)
      return Status::InvalidArgument(At(name, tl) + "bad PGM pixel value '" + tok.substr(0, 16) +
                                     "' (expected an integer in 0.." + std::to_string(img->maxval) +
                                     ")");
    img->pixels[i] = int(v);
  }
  std::string extra;
  int el = 0;
  if (in->NextToken(&extra, &el))
    return Status::InvalidArgument(At(name, el) + "PGM has more than the " + std::to_string(count) +
                                   " pixel values its header announces");
  return Status::Ok();
}

}  // namespace

Result<PgmImage> ParsePgm(const std::string& bytes, const std::string& name) {
  PgmCursor in(bytes, name);
  PgmImage img;
  bool binary = false;
  if (Status s = ReadHeader(&in, &img, &binary); !s.ok()) return s;
  Status s = binary ? ReadP5Raster(&in, &img) : ReadP2Raster(&in, &img);
  if (!s.ok()) return s;
  return img;
}

}  // namespace rescueplan::client
