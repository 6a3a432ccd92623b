// The browser console's files (server/src/http/console/*), compiled into the binary by
// server/src/http/embed_console.cmake at build time, so the server needs no files at run time and
// the page loads nothing from elsewhere.
//
// Thread-safety: constant data; safe from any thread.
#pragma once

#include <cstddef>
#include <string>

namespace rescueplan::server {

struct ConsoleAsset {
  const char* path;          // Relative to server/src/http/console, e.g. "app.js".
  const char* content_type;  // e.g. "text/javascript; charset=utf-8".
  const unsigned char* data;
  std::size_t size;
};

// The asset at `path` (relative, e.g. "index.html"), or nullptr.
const ConsoleAsset* FindConsoleAsset(const std::string& path);

}  // namespace rescueplan::server
