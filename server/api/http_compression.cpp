#include "server/api/http_compression.h"

#include <zlib.h>

#include <cctype>
#include <stdexcept>

namespace orbitlab::server {

namespace {

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

bool compressible(const std::string& content_type) {
  const std::string type = lower(content_type.substr(0, content_type.find(';')));
  if (type == "text/event-stream") return false;
  return type.rfind("text/", 0) == 0 || type == "application/json" || type == "application/javascript" ||
         type == "image/svg+xml" || type.rfind("application/ccsds-", 0) == 0;
}

constexpr std::size_t kSmallestWorthCompressing = 1024;

}  // namespace

bool accepts_gzip(std::string_view accept_encoding) {
  const std::string header = lower(accept_encoding);
  std::string_view rest = header;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    std::string_view item = trim(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    const std::size_t semicolon = item.find(';');
    const std::string_view coding = trim(item.substr(0, semicolon));
    if (coding != "gzip" && coding != "*") continue;
    if (semicolon == std::string_view::npos) return true;
    const std::string_view parameter = trim(item.substr(semicolon + 1));
    if (parameter.rfind("q=", 0) != 0) return true;
    const std::string_view q = parameter.substr(2);
    return q.find_first_not_of("0.") != std::string_view::npos;  // q=0, q=0.0, q=0.000: refused
  }
  return false;
}

struct GzipWriter::State {
  z_stream z{};
};

GzipWriter::GzipWriter(int level) : state_(std::make_unique<State>()) {
  // windowBits 15 + 16: a gzip header and trailer around the deflate stream.
  if (deflateInit2(&state_->z, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw std::runtime_error("zlib: deflateInit2 failed");
  }
}

GzipWriter::~GzipWriter() { deflateEnd(&state_->z); }

void GzipWriter::write(std::string_view input, std::string& out, bool last) {
  z_stream& z = state_->z;
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(input.data()));
  z.avail_in = static_cast<uInt>(input.size());
  const int flush = last ? Z_FINISH : Z_NO_FLUSH;
  for (;;) {
    const std::size_t before = out.size();
    const std::size_t room = std::max<std::size_t>(16 * 1024, deflateBound(&z, z.avail_in));
    out.resize(before + room);
    z.next_out = reinterpret_cast<Bytef*>(out.data() + before);
    z.avail_out = static_cast<uInt>(room);
    const int status = deflate(&z, flush);
    out.resize(before + room - z.avail_out);
    if (status == Z_STREAM_ERROR) throw std::runtime_error("zlib: deflate failed");
    if (last ? status == Z_STREAM_END : (z.avail_in == 0 && z.avail_out > 0)) return;
  }
}

bool gzip_response(const HttpRequest& request, HttpResponse& response, int level) {
  if (level <= 0 || !accepts_gzip(request.header("Accept-Encoding"))) return false;
  if (response.headers.count("Content-Encoding") || !compressible(response.content_type)) return false;
  if (!response.producer && response.body.size() < kSmallestWorthCompressing) return false;
  if (response.status < 200 || response.status == 204 || response.status == 304) return false;
  response.headers.emplace("Content-Encoding", "gzip");
  response.headers.emplace("Vary", "Accept-Encoding");
  if (const auto tag = response.headers.find("ETag"); tag != response.headers.end() && tag->second.size() >= 2 &&
                                                      tag->second.back() == '"') {
    tag->second.insert(tag->second.size() - 1, "-gz");
  }
  if (!response.producer) {
    std::string packed;
    GzipWriter(level).write(response.body, packed, true);
    response.body = std::move(packed);
    return true;
  }
  // A pull that produced text but no compressed byte yet pulls again at once: an empty piece
  // would tell the transport that nothing is ready and make it wait.
  auto writer = std::make_shared<GzipWriter>(level);
  response.producer = [inner = std::move(response.producer), writer](std::string& out) {
    for (;;) {
      std::string raw;
      const bool more = inner(raw);
      writer->write(raw, out, !more);
      if (!more) return false;
      if (!out.empty() || raw.empty()) return true;
    }
  };
  return true;
}

}  // namespace orbitlab::server
