#include "server/auth/access_tokens.h"

#include <gtest/gtest.h>

namespace orbitlab::server {
namespace {

using namespace std::chrono_literals;

TEST(Sha256Hex, KnownDigests) {
  // FIPS 180-2 test vector and the empty string.
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

std::string tokens_json() {
  return R"([{"tenant": "red", "token_sha256": ")" + sha256_hex("red-secret") +
         R"("}, {"tenant": "ops", "token_sha256": ")" + sha256_hex("ops-secret") + R"(", "admin": true}])";
}

TEST(AccessTokens, PresentedTokensMapToTheirTenantAndScope) {
  const AccessTokens tokens = AccessTokens::parse(tokens_json(), "test");
  EXPECT_EQ(tokens.size(), 2u);
  ASSERT_TRUE(tokens.lookup("red-secret"));
  EXPECT_EQ(tokens.lookup("red-secret")->tenant, "red");
  EXPECT_FALSE(tokens.lookup("red-secret")->admin);
  EXPECT_TRUE(tokens.lookup("ops-secret")->admin);
  EXPECT_FALSE(tokens.lookup("red-secre"));
  EXPECT_FALSE(tokens.lookup(sha256_hex("red-secret")));  // the hash itself is no token
}

TEST(AccessTokens, BadFilesAreRefusedWithTheEntryAndTheReason) {
  const auto message = [](const std::string& json) {
    try {
      AccessTokens::parse(json, "t.json");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string hash = sha256_hex("x");
  EXPECT_NE(message("{").find("tokens file t.json: not JSON"), std::string::npos);
  EXPECT_NE(message("{}").find("expected a JSON list"), std::string::npos);
  EXPECT_NE(message("[]").find("no tokens"), std::string::npos);
  EXPECT_NE(message(R"([{"tenant": "a", "token": "plain"}])").find("entry 0: unknown key \"token\""), std::string::npos);
  EXPECT_NE(message(R"([{"tenant": "a b", "token_sha256": ")" + hash + R"("}])").find("entry 0: tenant"), std::string::npos);
  EXPECT_NE(message(R"([{"tenant": "a", "token_sha256": "abc"}])").find("64 hex digits"), std::string::npos);
  EXPECT_NE(message(R"([{"tenant": "a", "token_sha256": ")" + hash + R"(", "admin": "yes"}])").find("admin must be"),
            std::string::npos);
  EXPECT_NE(message(R"([{"tenant": "a", "token_sha256": ")" + hash + R"("}, {"tenant": "b", "token_sha256": ")" + hash +
                    R"("}])")
                .find("entry 1: the same token appears twice"),
            std::string::npos);
}

TEST(BearerToken, OnlyTheBearerSchemeWithAToken) {
  EXPECT_EQ(bearer_token("Bearer abc"), "abc");
  EXPECT_EQ(bearer_token("bearer  abc "), "abc");
  EXPECT_FALSE(bearer_token("Basic abc"));
  EXPECT_FALSE(bearer_token("Bearer "));
  EXPECT_FALSE(bearer_token("abc"));
}

TEST(RateLimiter, BurstThenTheRate) {
  RateLimiter limiter(10, 3);
  const auto t0 = RateLimiter::Clock::now();
  double wait = 0;
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(limiter.allow("a", t0, wait));
  EXPECT_FALSE(limiter.allow("a", t0, wait));
  EXPECT_NEAR(wait, 0.1, 1e-9);
  EXPECT_TRUE(limiter.allow("b", t0, wait));  // buckets are per key
  EXPECT_TRUE(limiter.allow("a", t0 + 100ms, wait));
  EXPECT_FALSE(limiter.allow("a", t0 + 100ms, wait));
  RateLimiter off(0, 1);
  for (int k = 0; k < 100; ++k) EXPECT_TRUE(off.allow("a", t0, wait));
}

TEST(Authenticator, WithoutTokensEveryoneIsTheAnonymousOperator) {
  Authenticator auth(std::nullopt, false, 0, 1);
  const auto a = auth.admit(std::nullopt);
  ASSERT_EQ(a.outcome, Authenticator::Outcome::kAdmitted);
  EXPECT_TRUE(a.caller.admin);
  EXPECT_EQ(a.caller.tenant, "");
  EXPECT_EQ(auth.admit(std::string("some-token")).outcome, Authenticator::Outcome::kUnauthenticated);
}

TEST(Authenticator, WithTokensAnonymousOnlyWhenAllowed) {
  Authenticator closed(AccessTokens::parse(tokens_json(), "t"), false, 0, 1);
  EXPECT_EQ(closed.admit(std::nullopt).outcome, Authenticator::Outcome::kUnauthenticated);
  EXPECT_EQ(closed.admit(std::string("wrong")).outcome, Authenticator::Outcome::kUnauthenticated);
  const auto red = closed.admit(std::string("red-secret"));
  ASSERT_EQ(red.outcome, Authenticator::Outcome::kAdmitted);
  EXPECT_EQ(red.caller.tenant, "red");

  Authenticator open(AccessTokens::parse(tokens_json(), "t"), true, 0, 1);
  const auto anonymous = open.admit(std::nullopt);
  ASSERT_EQ(anonymous.outcome, Authenticator::Outcome::kAdmitted);
  EXPECT_FALSE(anonymous.caller.admin);  // with tokens, anonymous is a tenant like others
  EXPECT_EQ(open.admit(std::string("wrong")).outcome, Authenticator::Outcome::kUnauthenticated);
}

TEST(Authenticator, AnAuthorizationValueOtherThanBearerIsRefused) {
  Authenticator auth(AccessTokens::parse(tokens_json(), "t"), true, 0, 1);
  EXPECT_EQ(auth.admit_authorization("Bearer red-secret").caller.tenant, "red");
  EXPECT_EQ(auth.admit_authorization(std::nullopt).outcome, Authenticator::Outcome::kAdmitted);  // anonymous
  const auto basic = auth.admit_authorization("Basic cmVkOnB3");
  EXPECT_EQ(basic.outcome, Authenticator::Outcome::kUnauthenticated);  // not silently anonymous
  EXPECT_NE(basic.message.find("Bearer <token>"), std::string::npos);
}

TEST(Authenticator, EachTokenHasItsOwnRate) {
  Authenticator auth(AccessTokens::parse(tokens_json(), "t"), false, 1, 2);
  EXPECT_EQ(auth.admit(std::string("red-secret")).outcome, Authenticator::Outcome::kAdmitted);
  EXPECT_EQ(auth.admit(std::string("red-secret")).outcome, Authenticator::Outcome::kAdmitted);
  const auto limited = auth.admit(std::string("red-secret"));
  EXPECT_EQ(limited.outcome, Authenticator::Outcome::kRateLimited);
  EXPECT_GT(limited.retry_after_s, 0);
  EXPECT_EQ(auth.admit(std::string("ops-secret")).outcome, Authenticator::Outcome::kAdmitted);
}

}  // namespace
}  // namespace orbitlab::server
