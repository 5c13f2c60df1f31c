#include "server/api/http_compression.h"

#include <zlib.h>

#include <gtest/gtest.h>

namespace orbitlab::server {
namespace {

std::string gunzip(const std::string& packed) {
  z_stream z{};
  EXPECT_EQ(inflateInit2(&z, 15 + 16), Z_OK);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
  z.avail_in = static_cast<uInt>(packed.size());
  std::string out;
  int status = Z_OK;
  while (status == Z_OK) {
    char buffer[16384];
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    status = inflate(&z, Z_NO_FLUSH);
    out.append(buffer, sizeof buffer - z.avail_out);
  }
  EXPECT_EQ(status, Z_STREAM_END);
  inflateEnd(&z);
  return out;
}

TEST(HttpCompression, AcceptEncodingIsReadAsRfc9110Says) {
  EXPECT_TRUE(accepts_gzip("gzip, deflate, br, zstd"));
  EXPECT_TRUE(accepts_gzip("br;q=1.0, GZIP;q=0.5"));
  EXPECT_TRUE(accepts_gzip("*"));
  EXPECT_FALSE(accepts_gzip(""));
  EXPECT_FALSE(accepts_gzip("br, deflate"));
  EXPECT_FALSE(accepts_gzip("gzip;q=0"));
  EXPECT_FALSE(accepts_gzip("gzip;q=0.000, identity"));
  EXPECT_FALSE(accepts_gzip("x-gzip-not"));
}

TEST(HttpCompression, WholeAndStreamedBodiesRoundTrip) {
  std::string text;
  for (int k = 0; k < 20000; ++k) text += "{\"t_s\":" + std::to_string(k * 60) + ",\"values\":[1.5,\"NaN\"]},";
  HttpRequest request;
  request.headers.emplace("accept-encoding", "gzip");

  HttpResponse whole;
  whole.content_type = "application/json";
  whole.body = text;
  whole.headers.emplace("ETag", "\"j1-5-json\"");
  ASSERT_TRUE(gzip_response(request, whole, 1));
  EXPECT_EQ(whole.header("Content-Encoding"), "gzip");
  EXPECT_EQ(whole.header("ETag"), "\"j1-5-json-gz\"");
  EXPECT_LT(whole.body.size(), text.size() / 4);
  EXPECT_EQ(gunzip(whole.body), text);

  // Pieces of 1 KiB, with "nothing yet" pulls between them: the compressed stream is the text.
  HttpResponse streamed;
  streamed.content_type = "text/csv";
  auto offset = std::make_shared<std::size_t>(0);
  auto idle = std::make_shared<bool>(false);
  streamed.producer = [text, offset, idle](std::string& out) {
    if ((*idle = !*idle)) return true;  // every other pull has nothing ready
    out += text.substr(*offset, 1024);
    *offset += 1024;
    return *offset < text.size();
  };
  ASSERT_TRUE(gzip_response(request, streamed, 6));
  std::string packed;
  for (bool more = true; more;) more = streamed.producer(packed);
  EXPECT_EQ(gunzip(packed), text);
}

TEST(HttpCompression, WhatIsNotCompressed) {
  HttpRequest browser;
  browser.headers.emplace("Accept-Encoding", "gzip");
  const auto answer = [](const char* type, std::size_t size) {
    HttpResponse res;
    res.content_type = type;
    res.body.assign(size, 'a');
    return res;
  };
  HttpResponse small = answer("application/json", 100);
  EXPECT_FALSE(gzip_response(browser, small, 1));
  HttpResponse binary = answer("application/x-protobuf", 100000);
  EXPECT_FALSE(gzip_response(browser, binary, 1));
  HttpResponse events = answer("text/event-stream", 100000);
  EXPECT_FALSE(gzip_response(browser, events, 1));
  HttpResponse already = answer("text/javascript", 100000);
  already.headers.emplace("Content-Encoding", "gzip");
  EXPECT_FALSE(gzip_response(browser, already, 1));
  HttpResponse json = answer("application/json", 100000);
  EXPECT_FALSE(gzip_response(HttpRequest{}, json, 1)) << "the client did not offer gzip";
  EXPECT_FALSE(gzip_response(browser, json, 0)) << "--http-gzip-level 0";
}

}  // namespace
}  // namespace orbitlab::server
