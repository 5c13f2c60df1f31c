#pragma once
// Access control of the transports. AccessTokens is the --tokens file: a JSON list of
// {"tenant": "...", "token_sha256": "<64 hex digits>", "admin": false}; only hashes are on disk,
// a presented token is hashed and looked up. Authenticator turns a request's bearer token into a
// Caller (server/jobs/caller.h) or a refusal: unknown token, missing token where anonymous
// access is off, or a caller over its rate. REST (Authorization header) and gRPC
// (`authorization` metadata) share it, so the rules are the same on both.
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/jobs/caller.h"

namespace orbitlab::server {

// Lower-case hex SHA-256 of `text`: how a token is written into the tokens file.
std::string sha256_hex(std::string_view text);

class AccessTokens {
 public:
  // Throws std::runtime_error naming the source, the entry and what is wrong with it.
  static AccessTokens parse(const std::string& json_text, const std::string& source);
  static AccessTokens load(const std::filesystem::path& file);
  std::optional<Caller> lookup(std::string_view token) const { return lookup_hash(sha256_hex(token)); }
  std::optional<Caller> lookup_hash(const std::string& token_sha256) const;
  std::size_t size() const { return by_hash_.size(); }

 private:
  std::unordered_map<std::string, Caller> by_hash_;
};

// "Bearer <token>" (scheme case-insensitive) -> the token; nullopt for anything else.
std::optional<std::string> bearer_token(std::string_view authorization);

// A token bucket per caller: `rate` requests a second on average, bursts of up to `burst`.
class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;
  RateLimiter(double rate_per_s, double burst) : rate_(rate_per_s), burst_(burst) {}
  // Takes one request from the key's bucket; false (with the wait until the next one is
  // allowed) when it is empty. A rate of 0 allows everything.
  bool allow(const std::string& key, Clock::time_point now, double& retry_after_s);

 private:
  struct Bucket {
    double tokens;
    Clock::time_point updated;
  };
  double rate_, burst_;
  std::mutex mutex_;
  std::map<std::string, Bucket> buckets_;
};

class Authenticator {
 public:
  // No tokens: every request is anonymous, and the anonymous caller is the operator (the
  // single-user loopback set-up). With tokens: a request without one is anonymous (its own
  // tenant, no admin) when allow_anonymous, refused otherwise.
  Authenticator(std::optional<AccessTokens> tokens, bool allow_anonymous, double rate_per_s, double burst);

  enum class Outcome { kAdmitted, kUnauthenticated, kRateLimited };
  struct Admission {
    Outcome outcome = Outcome::kUnauthenticated;
    Caller caller;
    std::string message;      // why it was refused
    double retry_after_s = 0; // kRateLimited
  };
  // `token`: the presented bearer token, if any.
  Admission admit(const std::optional<std::string>& token);
  // The same from an Authorization header / `authorization` metadata value, if any: anything
  // but "Bearer <token>" is refused.
  Admission admit_authorization(std::optional<std::string_view> authorization);
  bool tokens_enabled() const { return tokens_.has_value(); }

 private:
  std::optional<AccessTokens> tokens_;
  bool allow_anonymous_;
  RateLimiter limiter_;
};

}  // namespace orbitlab::server
