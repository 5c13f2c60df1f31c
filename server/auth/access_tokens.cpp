#include "server/auth/access_tokens.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace orbitlab::server {

std::string sha256_hex(std::string_view text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("SHA-256 failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int k = 0; k < length; ++k) {
    hex += kHex[digest[k] >> 4];
    hex += kHex[digest[k] & 15];
  }
  return hex;
}

namespace {

bool valid_tenant(const std::string& t) {
  return !t.empty() && t.size() <= 64 && std::all_of(t.begin(), t.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '-' || c == '_' || c == '.';
  });
}

bool lower_hex_64(std::string s) {
  return s.size() == 64 && std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isdigit(c) || (c >= 'a' && c <= 'f');
  });
}

}  // namespace

AccessTokens AccessTokens::parse(const std::string& json_text, const std::string& source) {
  const auto fail = [&](const std::string& why) { throw std::runtime_error("tokens file " + source + ": " + why); };
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("not JSON (") + e.what() + ")");
  }
  if (!doc.is_array()) fail("expected a JSON list of {tenant, token_sha256, admin}");
  AccessTokens tokens;
  for (std::size_t k = 0; k < doc.size(); ++k) {
    const nlohmann::json& e = doc[k];
    const std::string where = "entry " + std::to_string(k) + ": ";
    if (!e.is_object()) fail(where + "expected an object");
    for (const auto& [key, value] : e.items()) {
      if (key != "tenant" && key != "token_sha256" && key != "admin") fail(where + "unknown key \"" + key + "\"");
    }
    if (!e.contains("tenant") || !e["tenant"].is_string() || !valid_tenant(e["tenant"].get<std::string>())) {
      fail(where + "tenant must be 1-64 characters of letters, digits, '-', '_' or '.'");
    }
    if (!e.contains("token_sha256") || !e["token_sha256"].is_string()) fail(where + "token_sha256 is missing");
    std::string hash = e["token_sha256"].get<std::string>();
    std::transform(hash.begin(), hash.end(), hash.begin(), [](unsigned char c) { return std::tolower(c); });
    if (!lower_hex_64(hash)) fail(where + "token_sha256 must be 64 hex digits (the SHA-256 of the token)");
    if (e.contains("admin") && !e["admin"].is_boolean()) fail(where + "admin must be true or false");
    Caller caller{e["tenant"].get<std::string>(), e.value("admin", false)};
    if (!tokens.by_hash_.emplace(hash, caller).second) fail(where + "the same token appears twice");
  }
  if (tokens.by_hash_.empty()) fail("no tokens");
  return tokens;
}

AccessTokens AccessTokens::load(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("tokens file " + file.string() + " cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), file.string());
}

std::optional<Caller> AccessTokens::lookup_hash(const std::string& token_sha256) const {
  const auto it = by_hash_.find(token_sha256);
  if (it == by_hash_.end()) return std::nullopt;
  return it->second;
}

std::optional<std::string> bearer_token(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t k = 0; k < kScheme.size(); ++k) {
    if (std::tolower(static_cast<unsigned char>(authorization[k])) != kScheme[k]) return std::nullopt;
  }
  std::string_view token = authorization.substr(kScheme.size());
  while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
  while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
  if (token.empty()) return std::nullopt;
  return std::string(token);
}

bool RateLimiter::allow(const std::string& key, Clock::time_point now, double& retry_after_s) {
  retry_after_s = 0;
  if (!(rate_ > 0)) return true;
  std::lock_guard lock(mutex_);
  auto [it, fresh] = buckets_.try_emplace(key, Bucket{burst_, now});
  Bucket& b = it->second;
  if (!fresh) {
    const double elapsed = std::chrono::duration<double>(now - b.updated).count();
    b.tokens = std::min(burst_, b.tokens + std::max(0.0, elapsed) * rate_);
    b.updated = now;
  }
  if (b.tokens >= 1) {
    b.tokens -= 1;
    return true;
  }
  retry_after_s = (1 - b.tokens) / rate_;
  return false;
}

Authenticator::Authenticator(std::optional<AccessTokens> tokens, bool allow_anonymous, double rate_per_s, double burst)
    : tokens_(std::move(tokens)), allow_anonymous_(allow_anonymous || !tokens_), limiter_(rate_per_s, std::max(1.0, burst)) {}

Authenticator::Admission Authenticator::admit_authorization(std::optional<std::string_view> authorization) {
  if (!authorization) return admit(std::nullopt);
  const auto token = bearer_token(*authorization);
  if (!token) {
    Admission refused;
    refused.message = "Authorization must be \"Bearer <token>\"";
    return refused;
  }
  return admit(token);
}

Authenticator::Admission Authenticator::admit(const std::optional<std::string>& token) {
  Admission a;
  std::string key;
  if (token && tokens_) {
    const std::string hash = sha256_hex(*token);
    const auto caller = tokens_->lookup_hash(hash);
    if (!caller) {
      a.message = "the access token is not valid";
      return a;
    }
    a.caller = *caller;
    key = "token:" + hash;
  } else if (token) {
    a.message = "this server takes no access tokens (it runs without --tokens)";
    return a;
  } else if (allow_anonymous_) {
    a.caller = tokens_ ? Caller::anonymous() : Caller::operator_of("");
    key = "anonymous";
  } else {
    a.message = "an access token is required (Authorization: Bearer <token>)";
    return a;
  }
  if (!limiter_.allow(key, RateLimiter::Clock::now(), a.retry_after_s)) {
    a.outcome = Outcome::kRateLimited;
    a.message = "rate limit exceeded; retry in " + std::to_string(static_cast<int>(std::ceil(a.retry_after_s))) + " s";
    return a;
  }
  a.outcome = Outcome::kAdmitted;
  return a;
}

}  // namespace orbitlab::server
