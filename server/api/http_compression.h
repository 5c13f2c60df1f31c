#pragma once
// gzip for HTTP answers (#14 item 12), decided by the server rather than by an HTTP library:
// cpp-httplib compressed every answer with Brotli at its highest quality whenever a browser
// offered `br` (a 4 MB result: 11.7 s). Here: gzip at --http-gzip-level (zlib, fast levels)
// for text-like bodies of 1 KiB and more when the client accepts gzip; never for event streams
// (an event must leave when it happens) or protobuf (doubles barely compress); the dashboard's
// files come pre-compressed from the build (RestHandler serves file.gz as is).

#include <memory>
#include <string>
#include <string_view>

#include "server/api/rest_handler.h"

namespace orbitlab::server {

// Accept-Encoding names gzip with a non-zero q (or "*").
bool accepts_gzip(std::string_view accept_encoding);

// A gzip stream (RFC 1952) written in pieces.
class GzipWriter {
 public:
  explicit GzipWriter(int level);
  ~GzipWriter();
  GzipWriter(const GzipWriter&) = delete;
  GzipWriter& operator=(const GzipWriter&) = delete;
  // Appends the compressed form of `input` to `out` (possibly nothing yet); `last` ends the stream.
  void write(std::string_view input, std::string& out, bool last);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Compresses `response` in place when `request` accepts gzip and the body is worth it: sets
// Content-Encoding and Vary, marks the ETag as the gzip variant ("tag" -> "tag-gz"), and wraps a
// streamed body's producer. Returns whether it did.
bool gzip_response(const HttpRequest& request, HttpResponse& response, int level);

}  // namespace orbitlab::server
