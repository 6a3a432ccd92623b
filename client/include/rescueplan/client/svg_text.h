// Text written into the client's SVG figures (render_svg.h, render_mission.h): names, titles and
// labels come from users and files, so the XML specials are escaped the same way in both.
//
// Thread-safety: pure functions.
#pragma once

#include <string>

namespace rescueplan::client {

// `s` with '&', '<', '>' and '"' as XML entities: safe in SVG text and in a quoted attribute.
inline std::string EscapeSvgText(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace rescueplan::client
