#include "server/api/rest_handler.h"
#include "server/api/json_mapping.h"
#include "server/api/result_export.h"
#include "server/api/rest_routes.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/jobs/job_kinds.h"
#include "server/store/sqlite_job_store.h"

namespace orbitlab::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

constexpr const char* kSmallOrbitJob = R"({"name": "t", "duration_s": 600, "sample_interval_s": 60,
  "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 420, "inclination_deg": 51.6}})";

// A real job manager and store in a temporary directory; requests go straight to the handler.
class RestHandlerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("orbitlab-rest-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "web" / "sub");
    std::ofstream(dir_ / "web" / "index.html") << "<html>orbitlab</html>";
    std::ofstream(dir_ / "web" / "sub" / "app.js") << "export {};";
    std::ofstream(dir_ / "secret.txt") << "SECRET";
    config_.web_root = dir_ / "web";
    store_ = std::make_unique<SqliteJobStore>(dir_ / "orbitlab.db");
    JobManagerConfig jm;
    jm.workers = 1;
    manager_ = std::make_unique<JobManager>(*store_, metrics_, jm);
    manager_->start();
  }
  void TearDown() override {
    handler_.reset();
    manager_.reset();
    store_.reset();
    fs::remove_all(dir_);
  }
  // Tokens: "alpha-token" (tenant alpha), "beta-token" (tenant beta), "ops-token" (admin).
  RestHandler& start(bool tokens = false, double rate_per_s = 0, double burst = 1) {
    std::optional<AccessTokens> list;
    if (tokens) {
      list = AccessTokens::parse(json::array({{{"tenant", "alpha"}, {"token_sha256", sha256_hex("alpha-token")}},
                                              {{"tenant", "beta"}, {"token_sha256", sha256_hex("beta-token")}},
                                              {{"tenant", "ops"}, {"token_sha256", sha256_hex("ops-token")}, {"admin", true}}})
                                     .dump(),
                                 "test");
    }
    auth_ = std::make_unique<Authenticator>(std::move(list), false, rate_per_s, burst);
    handler_ = std::make_unique<RestHandler>(*manager_, presets_, metrics_, *auth_, config_);
    return *handler_;
  }
  HttpResponse call(const std::string& method, const std::string& target, const std::string& body = "",
                    const std::string& token = "") {
    HttpRequest request = HttpRequest::from_target(method, target);
    request.body = body;
    if (!token.empty()) request.headers.emplace("authorization", "Bearer " + token);
    return handler_->handle(request);
  }
  std::string submit(const std::string& token = "") {
    const HttpResponse res = call("POST", "/v1/jobs", kSmallOrbitJob, token);
    EXPECT_EQ(res.status, 201) << res.body;
    return json::parse(res.body)["id"].get<std::string>();
  }
  json wait_finished(const std::string& id, const std::string& token = "") {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    for (;;) {
      json job = json::parse(call("GET", "/v1/jobs/" + id, "", token).body);
      const std::string state = job["state"];
      if (state != "JOB_STATE_QUEUED" && state != "JOB_STATE_RUNNING") return job;
      if (std::chrono::steady_clock::now() > deadline) return job;
      std::this_thread::sleep_for(10ms);
    }
  }
  static json error_of(const HttpResponse& res) { return json::parse(res.body)["error"]; }
  // The whole body: pulled to its end when streamed (results, events), as a transport would.
  static std::string body_of(const HttpResponse& res, std::size_t* pulls = nullptr) {
    if (!res.producer) return res.body;
    std::string body;
    std::size_t count = 0;
    for (bool more = true; more && count < 100000; ++count) more = res.producer(body);
    if (pulls) *pulls = count;
    return body;
  }

  fs::path dir_;
  ServerConfig config_;
  Metrics metrics_;
  PresetCatalog presets_ = PresetCatalog::built_in();
  std::unique_ptr<SqliteJobStore> store_;
  std::unique_ptr<JobManager> manager_;
  std::unique_ptr<Authenticator> auth_;
  std::unique_ptr<RestHandler> handler_;
};

TEST(HttpRequestTest, SplitsAndDecodesTheTarget) {
  const HttpRequest r = HttpRequest::from_target("GET", "/v1/jobs%2Fx?state=QUEUED&page_token=a%20b+c&flag");
  EXPECT_EQ(r.path, "/v1/jobs/x");
  EXPECT_EQ(r.param("state"), "QUEUED");
  EXPECT_EQ(r.param("page_token"), "a b c");
  EXPECT_EQ(r.param("flag"), "");
  EXPECT_FALSE(r.param("missing").has_value());
  // A truncated escape stays as it is.
  EXPECT_EQ(HttpRequest::from_target("GET", "/a%2").path, "/a%2");
}

TEST(HttpRequestTest, HeadersAreCaseInsensitive) {
  HttpRequest r;
  r.headers.emplace("Content-Type", "application/json");
  EXPECT_TRUE(r.has_header("content-type"));
  EXPECT_EQ(r.header("CONTENT-TYPE"), "application/json");
  EXPECT_EQ(r.header("Accept"), "");
}

TEST(RouteLabelTest, OneLabelPerRouteWhateverTheIds) {
  EXPECT_EQ(route_label("/v1/jobs/abc"), "/v1/jobs/{id}");
  EXPECT_EQ(route_label("/v1/jobs/abc:cancel"), "/v1/jobs/{id}:cancel");
  EXPECT_EQ(route_label("/v1/jobs/abc/events"), "/v1/jobs/{id}/events");
  EXPECT_EQ(route_label("/v1/nothing/here"), "unmatched");
  EXPECT_EQ(route_label("/app.js"), "static");
  EXPECT_EQ(route_label("/healthz"), "/healthz");
}

TEST_F(RestHandlerTest, SubmitsRunsAndServesTheResultInEveryFormat) {
  start();
  const HttpResponse created = call("POST", "/v1/jobs", kSmallOrbitJob);
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string id = json::parse(created.body)["id"];
  EXPECT_EQ(created.header("Location"), "/v1/jobs/" + id);
  EXPECT_EQ(wait_finished(id)["state"], "JOB_STATE_SUCCEEDED");

  const HttpResponse as_json = call("GET", "/v1/jobs/" + id + "/result");
  ASSERT_EQ(as_json.status, 200);
  EXPECT_EQ(as_json.content_type, "application/json");
  const std::string json_body = body_of(as_json);
  EXPECT_EQ(json::parse(json_body)["samples"].size(), 11u);  // 0, 60, ..., 600 s

  const HttpResponse csv = call("GET", "/v1/jobs/" + id + "/result?format=csv");
  ASSERT_EQ(csv.status, 200);
  EXPECT_NE(csv.header("Content-Disposition").find("attachment"), std::string::npos);
  const std::string csv_body = body_of(csv);
  EXPECT_EQ(std::count(csv_body.begin(), csv_body.end(), '\n'), 12);  // header + 11 rows

  HttpRequest binary = HttpRequest::from_target("GET", "/v1/jobs/" + id + "/result");
  binary.headers.emplace("Accept", "application/x-protobuf");
  const HttpResponse protobuf = handler_->handle(binary);
  v1::Result result;
  ASSERT_TRUE(result.ParseFromString(body_of(protobuf)));
  EXPECT_EQ(result.samples_size(), 11);

  // The header: summary and columns without a sample (what the dashboard's summary reads).
  const HttpResponse header = call("GET", "/v1/jobs/" + id + "/result/header");
  ASSERT_EQ(header.status, 200) << header.body;
  const json head = json::parse(header.body);
  EXPECT_TRUE(head.value("samples", json::array()).empty());
  EXPECT_EQ(head["summary"], json::parse(json_body)["summary"]);
  EXPECT_EQ(head["columns"], json::parse(json_body)["columns"]);
  EXPECT_LT(header.body.size(), json_body.size());

  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?format=oem").status, 200);
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?format=aem").status, 409);
  const HttpResponse bad_format = call("GET", "/v1/jobs/" + id + "/result?format=xml");
  EXPECT_EQ(bad_format.status, 400);
  EXPECT_EQ(error_of(bad_format)["status"], "INVALID_ARGUMENT");
}

// #14 item 1: a result is streamed from the store page by page, and the streamed bytes are
// exactly the whole message's: protobuf's JSON mapping (NaN as "NaN"), its binary encoding,
// the CSV export.
TEST_F(RestHandlerTest, ResultsStreamPageByPageAndEqualTheWholeMessage) {
  start();
  // 5001 samples: three pages of 2000, chunks of 1024 in the store; NaN in the moving means.
  const std::string id = json::parse(call("POST", "/v1/jobs", R"({"name": "long", "duration_s": 5000,
      "sample_interval_s": 1, "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 420,
      "inclination_deg": 51.6, "step_s": 1}})").body)["id"];
  ASSERT_EQ(wait_finished(id)["state"], "JOB_STATE_SUCCEEDED");
  const v1::Result whole = manager_->result(id, Caller::operator_of(""));
  ASSERT_EQ(whole.samples_size(), 5001);

  std::size_t pulls = 0;
  const std::string json_body = body_of(call("GET", "/v1/jobs/" + id + "/result"), &pulls);
  EXPECT_EQ(json_body, to_json(whole));
  EXPECT_NE(json_body.find("\"NaN\""), std::string::npos);
  EXPECT_GE(pulls, 4u) << "the frame, then one page a pull";
  EXPECT_EQ(body_of(call("GET", "/v1/jobs/" + id + "/result?format=protobuf")), whole.SerializeAsString());
  EXPECT_EQ(body_of(call("GET", "/v1/jobs/" + id + "/result?format=csv")), result_csv(whole, "2000-01-01T12:00:00Z"));

  // Not finished, or another tenant's: the answer is decided before any byte is streamed.
  EXPECT_EQ(call("GET", "/v1/jobs/jnone/result").status, 404);

  // ?max_points=: evenly spaced samples, both ends kept, at most that many, in every format.
  const json decimated = json::parse(body_of(call("GET", "/v1/jobs/" + id + "/result?max_points=100")));
  const auto& kept = decimated["samples"];
  ASSERT_LE(kept.size(), 100u);
  ASSERT_GE(kept.size(), 90u);
  EXPECT_EQ(kept.front()["t_s"], 0);
  EXPECT_EQ(kept.back()["t_s"], 5000);
  EXPECT_EQ(kept[1]["t_s"].get<double>() - kept[0]["t_s"].get<double>(),
            kept[2]["t_s"].get<double>() - kept[1]["t_s"].get<double>());
  EXPECT_EQ(decimated["summary"], json::parse(json_body)["summary"]) << "the summary is the whole run's";
  v1::Result few;
  ASSERT_TRUE(few.ParseFromString(body_of(call("GET", "/v1/jobs/" + id + "/result?format=protobuf&max_points=10"))));
  EXPECT_LE(few.samples_size(), 10);
  EXPECT_EQ(few.samples(few.samples_size() - 1).t_s(), 5000);
  EXPECT_EQ(body_of(call("GET", "/v1/jobs/" + id + "/result?max_points=6000")), json_body) << "more than there are";
  for (const char* bad : {"1", "0", "-5", "x", "10.5"}) {
    EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?max_points=" + std::string(bad)).status, 400) << bad;
  }
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?format=oem&max_points=10").status, 400);
}

TEST_F(RestHandlerTest, BadInputIsAnErrorBodyWithTheFieldPath) {
  start();
  const HttpResponse unknown_field = call("POST", "/v1/jobs", R"({"orbit": {"perigee_km": 1}})");
  EXPECT_EQ(unknown_field.status, 400);
  EXPECT_EQ(error_of(unknown_field)["fields"][0]["path"], "orbit.perigee_km");

  const HttpResponse invalid = call("POST", "/v1/jobs", R"({"duration_s": 60, "sample_interval_s": 10,
      "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 420, "inclination_deg": 51.6, "eccentricity": 2}})");
  EXPECT_EQ(invalid.status, 400);
  EXPECT_FALSE(error_of(invalid)["fields"].empty());

  EXPECT_EQ(call("POST", "/v1/jobs", "").status, 400);
  EXPECT_EQ(call("GET", "/v1/jobs?state=SOMETIMES").status, 400);
  EXPECT_EQ(call("GET", "/v1/jobs?page_size=-1").status, 400);
  EXPECT_EQ(call("GET", "/v1/jobs?page_size=2x").status, 400);

  const HttpResponse missing = call("GET", "/v1/jobs/no-such-job");
  EXPECT_EQ(missing.status, 404);
  EXPECT_EQ(error_of(missing)["status"], "NOT_FOUND");
  EXPECT_EQ(call("POST", "/v1/jobs/no-such-job:cancel").status, 404);
  EXPECT_EQ(call("DELETE", "/v1/jobs/x").status, 404);
  EXPECT_EQ(call("GET", "/v1/unknown").status, 404);
}

// #18 item 6: a run cancelled while it ran serves what it produced, marked partial in the body,
// a header and the file name.
TEST_F(RestHandlerTest, ACancelledRunServesItsPartialResult) {
  start();
  const std::string id = json::parse(call("POST", "/v1/jobs", R"({"name": "long", "duration_s": 864000,
      "sample_interval_s": 10, "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 420,
      "inclination_deg": 51.6, "step_s": 1}})").body)["id"];
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (json::parse(call("GET", "/v1/jobs/" + id).body)["progress"].get<double>() < 0.001 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(call("POST", "/v1/jobs/" + id + ":cancel").status, 200);
  ASSERT_EQ(wait_finished(id)["state"], "JOB_STATE_CANCELLED");
  const HttpResponse res = call("GET", "/v1/jobs/" + id + "/result");
  ASSERT_EQ(res.status, 200) << res.body;
  EXPECT_EQ(res.header("Orbitlab-Result"), "partial");
  const json result = json::parse(body_of(res));
  EXPECT_EQ(result["partial"], true);
  EXPECT_TRUE(result["summary"].empty());
  EXPECT_GT(result["samples"].size(), 1u);
  const HttpResponse csv = call("GET", "/v1/jobs/" + id + "/result?format=csv");
  EXPECT_NE(csv.header("Content-Disposition").find(id + "-partial.csv"), std::string::npos);
  const std::string csv_body = body_of(csv);
  EXPECT_EQ(std::count(csv_body.begin(), csv_body.end(), '\n'), static_cast<long>(result["samples"].size()) + 1);
  const std::string oem = body_of(call("GET", "/v1/jobs/" + id + "/result?format=oem"));
  EXPECT_NE(oem.find("COMMENT partial: the job was cancelled"), std::string::npos);
}

TEST_F(RestHandlerTest, ListsCancelsAndFiltersByState) {
  start();
  const std::string id = submit();
  wait_finished(id);
  const json listed = json::parse(call("GET", "/v1/jobs?state=SUCCEEDED").body);
  ASSERT_EQ(listed["jobs"].size(), 1u);
  EXPECT_EQ(listed["jobs"][0]["id"], id);
  EXPECT_TRUE(json::parse(call("GET", "/v1/jobs?state=JOB_STATE_FAILED").body)["jobs"].empty());
  const HttpResponse late_cancel = call("POST", "/v1/jobs/" + id + ":cancel");
  EXPECT_EQ(late_cancel.status, 409);
  EXPECT_EQ(error_of(late_cancel)["status"], "FAILED_PRECONDITION");
}

// #19: DELETE /v1/jobs/{id} takes a finished job of the caller's tenant with its result; a
// running one is refused with 409 until it is cancelled.
TEST_F(RestHandlerTest, DeletesOnlyFinishedJobsOfTheCallersTenant) {
  start(/*tokens=*/true);
  const std::string id = submit("alpha-token");
  ASSERT_EQ(wait_finished(id, "alpha-token")["state"], "JOB_STATE_SUCCEEDED");
  EXPECT_EQ(call("DELETE", "/v1/jobs/" + id, "", "beta-token").status, 404);
  const std::string running = json::parse(call("POST", "/v1/jobs", R"({"name": "long", "duration_s": 864000,
      "sample_interval_s": 10, "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 420,
      "inclination_deg": 51.6, "step_s": 1}})", "alpha-token").body)["id"];
  const HttpResponse refused = call("DELETE", "/v1/jobs/" + running, "", "alpha-token");
  EXPECT_EQ(refused.status, 409);
  EXPECT_NE(error_of(refused)["message"].get<std::string>().find("cancel it"), std::string::npos);

  const HttpResponse deleted = call("DELETE", "/v1/jobs/" + id, "", "alpha-token");
  EXPECT_EQ(deleted.status, 204);
  EXPECT_TRUE(deleted.body.empty());
  EXPECT_EQ(call("GET", "/v1/jobs/" + id, "", "alpha-token").status, 404);
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result", "", "alpha-token").status, 404);
  EXPECT_EQ(call("DELETE", "/v1/jobs/" + id, "", "alpha-token").status, 404);

  ASSERT_EQ(call("POST", "/v1/jobs/" + running + ":cancel", "", "alpha-token").status, 200);
  ASSERT_EQ(wait_finished(running, "alpha-token")["state"], "JOB_STATE_CANCELLED");
  EXPECT_EQ(call("DELETE", "/v1/jobs/" + running, "", "ops-token").status, 204);  // an operator's reach
  EXPECT_TRUE(json::parse(call("GET", "/v1/jobs", "", "alpha-token").body)["jobs"].empty());
}

// #19: ?kind= and ?name= (a prefix) filter the list; an unknown kind is refused by the table.
TEST_F(RestHandlerTest, ListsFilterByKindAndNamePrefix) {
  start();
  const std::string first = submit();
  const HttpResponse other = call("POST", "/v1/jobs", R"({"name": "orbit-leo-check", "duration_s": 600,
      "sample_interval_s": 60, "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 420,
      "inclination_deg": 51.6}})");
  ASSERT_EQ(other.status, 201);
  const std::string second = json::parse(other.body)["id"];
  const auto ids = [&](const std::string& query) {
    std::vector<std::string> v;
    const json page = json::parse(call("GET", "/v1/jobs" + query).body);
    for (const auto& job : page["jobs"]) v.push_back(job["id"]);
    return v;
  };
  EXPECT_EQ(ids("?kind=orbit"), (std::vector<std::string>{second, first}));
  EXPECT_TRUE(ids("?kind=inspection").empty());
  EXPECT_EQ(ids("?name=orbit-leo"), std::vector<std::string>{second});
  EXPECT_EQ(ids("?name=t&kind=orbit"), std::vector<std::string>{first});
  EXPECT_TRUE(ids("?name=T").empty());  // case matters
  const HttpResponse bad = call("GET", "/v1/jobs?kind=rocket");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(error_of(bad)["fields"][0]["path"], "kind");
}

// The kind filter's accepted values are the registry's kinds, every one.
TEST(RestRoutesTest, TheKindFilterNamesEveryJobKind) {
  std::vector<std::string> kinds;
  for (const JobKind& kind : job_kinds()) kinds.emplace_back(kind.name);
  bool found = false;
  for (const RouteSpec& route : rest_routes()) {
    if (route.id != RouteId::kListJobs) continue;
    for (const QueryParameter& q : route.query) {
      if (q.name != "kind") continue;
      EXPECT_EQ(q.values, kinds);
      found = true;
    }
  }
  EXPECT_TRUE(found);
}

TEST_F(RestHandlerTest, TokensBindJobsToTenants) {
  start(/*tokens=*/true);
  const HttpResponse anonymous = call("GET", "/v1/jobs");
  EXPECT_EQ(anonymous.status, 401);
  EXPECT_NE(anonymous.header("WWW-Authenticate").find("Bearer"), std::string::npos);
  EXPECT_EQ(call("GET", "/v1/jobs", "", "wrong-token").status, 401);
  EXPECT_EQ(call("GET", "/healthz").status, 200);  // probes are open

  const std::string id = submit("alpha-token");
  EXPECT_EQ(call("GET", "/v1/jobs/" + id, "", "alpha-token").status, 200);
  const HttpResponse other = call("GET", "/v1/jobs/" + id, "", "beta-token");
  EXPECT_EQ(other.status, 404);
  EXPECT_EQ(error_of(other)["message"], "no job " + id);  // the same words as a missing id
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result/header", "", "beta-token").status, 404);

  // ?access_token= only where a browser cannot set headers (downloads, EventSource).
  wait_finished(id, "alpha-token");
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?format=csv&access_token=alpha-token").status, 200);
  EXPECT_EQ(call("GET", "/v1/jobs?access_token=alpha-token").status, 401);

  EXPECT_EQ(json::parse(call("GET", "/v1/whoami", "", "alpha-token").body)["tenant"], "alpha");
  EXPECT_EQ(call("GET", "/metrics", "", "alpha-token").status, 403);
  const HttpResponse metrics = call("GET", "/metrics", "", "ops-token");
  EXPECT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.body.find("orbitlab_"), std::string::npos);
}

// #14 item 9: what a browser marks as coming from another site may read nothing new and change
// nothing; the dashboard's own (same-origin) requests and header-less clients go through.
TEST_F(RestHandlerTest, StateChangingRequestsFromOtherSitesAreRefused) {
  start();
  const auto post = [&](std::initializer_list<std::pair<const char*, const char*>> headers) {
    HttpRequest request = HttpRequest::from_target("POST", "/v1/jobs");
    request.body = kSmallOrbitJob;
    request.headers.emplace("Host", "127.0.0.1:8080");
    for (const auto& [name, value] : headers) request.headers.emplace(name, value);
    return handler_->handle(request);
  };
  const HttpResponse evil = post({{"Origin", "http://evil.example"}});
  EXPECT_EQ(evil.status, 403);
  EXPECT_NE(error_of(evil)["message"].get<std::string>().find("Origin http://evil.example"), std::string::npos);
  EXPECT_EQ(post({{"Sec-Fetch-Site", "cross-site"}}).status, 403);
  EXPECT_EQ(post({{"Origin", "http://127.0.0.1:9999"}}).status, 403);  // another port is another origin
  EXPECT_EQ(post({{"Origin", "null"}}).status, 403);
  EXPECT_EQ(post({{"Origin", "http://127.0.0.1:8080"}, {"Sec-Fetch-Site", "same-origin"}}).status, 201);
  EXPECT_EQ(post({}).status, 201);  // curl, the CLI
  HttpRequest read = HttpRequest::from_target("GET", "/v1/jobs");
  read.headers.emplace("Sec-Fetch-Site", "cross-site");
  EXPECT_EQ(handler_->handle(read).status, 200);  // reads are the Host check's
}

// #18 item 3: --cors-origin lets a page of that origin call the API (a notebook widget, Open
// MCT): preflight answered, the origin echoed with Vary, its POSTs admitted; other origins stay
// refused as above, and without the flag nothing changes.
TEST_F(RestHandlerTest, CorsOriginsGetPreflightAndHeaders) {
  config_.cors_origins = {"http://notebook.example:8888"};
  start();
  const auto request = [&](const char* method, const char* target, const char* origin) {
    HttpRequest r = HttpRequest::from_target(method, target);
    r.headers.emplace("Host", "127.0.0.1:8080");
    r.headers.emplace("Origin", origin);
    r.headers.emplace("Sec-Fetch-Site", "cross-site");
    return r;
  };
  HttpRequest preflight = request("OPTIONS", "/v1/jobs", "http://notebook.example:8888");
  preflight.headers.emplace("Access-Control-Request-Method", "POST");
  preflight.headers.emplace("Access-Control-Request-Headers", "content-type, authorization");
  const HttpResponse allowed = handler_->handle(preflight);
  EXPECT_EQ(allowed.status, 204);
  EXPECT_EQ(allowed.header("Access-Control-Allow-Origin"), "http://notebook.example:8888");
  EXPECT_NE(allowed.header("Access-Control-Allow-Methods").find("POST"), std::string::npos);
  EXPECT_NE(allowed.header("Access-Control-Allow-Headers").find("Authorization"), std::string::npos);
  EXPECT_EQ(allowed.header("Vary"), "Origin");

  HttpRequest post = request("POST", "/v1/jobs", "http://notebook.example:8888");
  post.body = kSmallOrbitJob;
  const HttpResponse created = handler_->handle(post);
  EXPECT_EQ(created.status, 201) << created.body;
  EXPECT_EQ(created.header("Access-Control-Allow-Origin"), "http://notebook.example:8888");
  EXPECT_NE(created.header("Access-Control-Expose-Headers").find("Location"), std::string::npos);

  HttpRequest other = request("OPTIONS", "/v1/jobs", "http://evil.example");
  other.headers.emplace("Access-Control-Request-Method", "POST");
  EXPECT_EQ(handler_->handle(other).status, 403);
  HttpRequest evil_post = request("POST", "/v1/jobs", "http://evil.example");
  evil_post.body = kSmallOrbitJob;
  const HttpResponse refused = handler_->handle(evil_post);
  EXPECT_EQ(refused.status, 403);
  EXPECT_EQ(refused.header("Access-Control-Allow-Origin"), "");

  config_.cors_origins.clear();  // off by default: the same page's preflight is refused
  EXPECT_EQ(handler_->handle(preflight).status, 403);
  EXPECT_EQ(handler_->handle(preflight).header("Access-Control-Allow-Origin"), "");
}

// #14 item 9: DNS rebinding. A page whose name resolves to this server sends its own name as
// Host; only IP literals, localhost, the listen host and --allowed-hosts are answered, and the
// probes whatever the Host (kubelet sends the pod address, a Service its name).
TEST_F(RestHandlerTest, OnlyKnownHostNamesAreAnswered) {
  config_.http_listen = "orbitlab.internal:8080";
  config_.allowed_hosts = {"orbitlab.example.org", ".svc.cluster.local"};
  start();
  const auto get = [&](const std::string& path, const char* host) {
    HttpRequest request = HttpRequest::from_target("GET", path);
    if (host) request.headers.emplace("Host", host);
    return handler_->handle(request);
  };
  for (const char* host : {"127.0.0.1:8080", "[::1]:8080", "10.1.2.3", "localhost:8080", "LocalHost.",
                           "orbitlab.internal:8080", "orbitlab.example.org", "orbitlab.ns.svc.cluster.local:80"}) {
    EXPECT_EQ(get("/v1/jobs", host).status, 200) << host;
  }
  EXPECT_EQ(get("/v1/jobs", nullptr).status, 200);  // no Host: not a browser
  for (const char* host : {"attacker.example", "attacker.example:8080", "orbitlab.example.org.evil.example",
                           "svc.cluster.local.evil", "127.0.0.1.nip.io"}) {
    const HttpResponse refused = get("/v1/jobs", host);
    EXPECT_EQ(refused.status, 403) << host;
    EXPECT_NE(error_of(refused)["message"].get<std::string>().find("--allowed-hosts"), std::string::npos);
    EXPECT_EQ(get("/", host).status, 403) << "the dashboard too";
  }
  EXPECT_EQ(get("/healthz", "attacker.example").status, 200);
  EXPECT_EQ(get("/readyz", "10-1-2-3.pod.example").status, 200);
  config_.allowed_hosts = {"*"};
  EXPECT_EQ(get("/v1/jobs", "anything.example").status, 200);
}

TEST_F(RestHandlerTest, RateLimitAnswers429WithRetryAfter) {
  start(/*tokens=*/true, /*rate_per_s=*/0.001, /*burst=*/2);
  EXPECT_EQ(call("GET", "/v1/presets", "", "alpha-token").status, 200);
  EXPECT_EQ(call("GET", "/v1/presets", "", "alpha-token").status, 200);
  const HttpResponse limited = call("GET", "/v1/presets", "", "alpha-token");
  EXPECT_EQ(limited.status, 429);
  EXPECT_FALSE(limited.header("Retry-After").empty());
  EXPECT_EQ(call("GET", "/v1/presets", "", "beta-token").status, 200);  // buckets are per token
}

TEST_F(RestHandlerTest, PresetsByName) {
  start();
  EXPECT_EQ(json::parse(call("GET", "/v1/presets").body)["presets"].size(), presets_.all().size());
  const HttpResponse one = call("GET", "/v1/presets/orbit-leo-j2-1day");
  ASSERT_EQ(one.status, 200);
  EXPECT_EQ(json::parse(one.body)["name"], "orbit-leo-j2-1day");
  EXPECT_EQ(call("GET", "/v1/presets/none-such").status, 404);
}

// The route table is the one list: every entry answers (not "no route"), and the document the
// server serves describes exactly its routes.
TEST_F(RestHandlerTest, EveryRouteOfTheTableIsServedAndDescribed) {
  start();
  const json document = json::parse(call("GET", "/v1/openapi.json").body);
  std::size_t operations = 0;
  for (const RouteSpec& route : rest_routes()) {
    std::string path = route.path;
    for (std::size_t open; (open = path.find('{')) != std::string::npos;) path.replace(open, path.find('}') - open + 1, "x");
    const HttpResponse res = call(route.method, path);
    EXPECT_EQ(body_of(res).find("no route"), std::string::npos) << route.method << " " << path;
    std::string method = route.method;
    std::transform(method.begin(), method.end(), method.begin(), ::tolower);
    EXPECT_TRUE(document["paths"][route.path].contains(method)) << route.method << " " << route.path;
    ++operations;
  }
  std::size_t described = 0;
  for (const auto& [path, item] : document["paths"].items()) described += item.size();
  EXPECT_EQ(described, operations);
  EXPECT_EQ(document["openapi"], "3.0.3");
}

TEST_F(RestHandlerTest, OpenApiDocumentIsOpenAndRevalidates) {
  start(/*tokens=*/true);
  const HttpResponse first = call("GET", "/v1/openapi.json");
  ASSERT_EQ(first.status, 200);
  EXPECT_EQ(first.content_type, "application/json");
  ASSERT_FALSE(first.header("ETag").empty());
  HttpRequest again = HttpRequest::from_target("GET", "/v1/openapi.json");
  again.headers.emplace("If-None-Match", first.header("ETag"));
  EXPECT_EQ(handler_->handle(again).status, 304);
}

// An enumerated query parameter takes the table's values only, and says which.
TEST_F(RestHandlerTest, EnumeratedQueryParametersAreCheckedByTheTable) {
  start();
  const std::string id = submit();
  wait_finished(id);
  const HttpResponse bad = call("GET", "/v1/jobs/" + id + "/result?format=xlsx");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(error_of(bad)["fields"][0]["path"], "format");
  EXPECT_NE(error_of(bad)["message"].get<std::string>().find("summary_csv"), std::string::npos);
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?format=oem&frame=ITRF").status, 400);
  EXPECT_EQ(call("GET", "/v1/jobs/" + id + "/result?format=oem&frame=GCRF").status, 200);
}

TEST_F(RestHandlerTest, EventStreamIsPulledUntilTheFinalStatus) {
  start();
  const std::string id = submit();
  const HttpResponse res = call("GET", "/v1/jobs/" + id + "/events");
  ASSERT_EQ(res.status, 200);
  EXPECT_EQ(res.content_type, "text/event-stream");
  ASSERT_TRUE(static_cast<bool>(res.producer));
  // A pull never waits for news: the test, like the transport, pulls again after a pause.
  std::string stream;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (bool more = true; more && std::chrono::steady_clock::now() < deadline;) {
    std::string piece;
    more = res.producer(piece);
    if (piece.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    stream += piece;
  }
  EXPECT_NE(stream.find("event: samples"), std::string::npos);
  const std::size_t last = stream.rfind("event: status");
  ASSERT_NE(last, std::string::npos);
  EXPECT_NE(stream.find("JOB_STATE_SUCCEEDED", last), std::string::npos);
  std::string after;
  EXPECT_FALSE(res.producer(after));  // a finished stream stays finished
  EXPECT_TRUE(after.empty());
}

TEST_F(RestHandlerTest, StopEndsStreamsAndReadiness) {
  start();
  EXPECT_EQ(call("GET", "/readyz").status, 200);
  handler_->stop();
  EXPECT_EQ(call("GET", "/readyz").status, 503);
}

TEST_F(RestHandlerTest, StaticFilesOnlyFromInsideTheWebRoot) {
  start();
  const HttpResponse index = call("GET", "/");
  ASSERT_EQ(index.status, 200);
  EXPECT_EQ(index.body, "<html>orbitlab</html>");
  EXPECT_EQ(index.content_type, "text/html");
  const HttpResponse script = call("GET", "/sub/app.js");
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(script.content_type, "text/javascript");
  for (const char* escape : {"/../secret.txt", "/sub/../../secret.txt", "/%2e%2e/secret.txt", "/sub/..%2f..%2fsecret.txt",
                             "/..\\secret.txt", "/nothing.js"}) {
    const HttpResponse res = call("GET", escape);
    EXPECT_EQ(res.status, 404) << escape;
    EXPECT_EQ(res.body.find("SECRET"), std::string::npos) << escape;
  }
  EXPECT_EQ(call("POST", "/index.html", "{}").status, 404);
  // A directory without its slash is sent to it, so that its page's relative links resolve.
  const HttpResponse directory = call("GET", "/sub");
  EXPECT_EQ(directory.status, 301);
  EXPECT_EQ(directory.header("Location"), "/sub/");
}

}  // namespace
}  // namespace orbitlab::server
