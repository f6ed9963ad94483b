// The HTTP gateway's router without a socket (router.hpp), over a real ServiceCore on a
// temporary store with the core's test doubles (SineEngine, HalfSumAnalyzer) and a test
// catalogue: route matching and the JSON mapping of the answers, paths and methods the API
// lacks, query parameters a path does not take, errors mapped to their status and the JSON
// body with the field (docs/server.md, "The HTTP API"), the bearer rule, static files. The
// expected statuses and messages are the ones docs/server.md documents and server_http_test
// checks over a real connection.
#include "server/http/router.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <functional>
#include <thread>

#include "server/core/test_doubles.hpp"
#include "server/executor/executor.hpp"
#include "tests/testing/temp_dir.hpp"
#include "tests/testing/wait.hpp"

namespace basintwin::server {
namespace {

using namespace std::chrono_literals;
using basintwin::testing::wait_until;
using nlohmann::json;
using verb = boost::beast::http::verb;

constexpr const char* kToken = "0123456789abcdef-secret";

std::string sine_spec(double amplitude) {
  return R"({"name":"F11","wave":{"type":"focused","focus_amplitude":)" +
         std::to_string(amplitude) + R"(,"tp":1.0},"duration":0.5,"dt":0.01})";
}

// A catalogue of no case whose list() fails as a bug would: the router's 500.
class BrokenCatalog : public CatalogSource {
 public:
  std::vector<CaseSummary> list() const override { throw std::runtime_error("catalogue bug"); }
  std::optional<CatalogCase> get(const std::string&) const override { return std::nullopt; }
  std::string names() const override { return "F11, F14"; }
  ValidatedCase validate(const std::string&) const override {
    throw ServiceError(ErrorCode::kInvalidArgument, "wave.tp = -1 is not allowed: must be > 0",
                       "wave.tp");
  }
};

class RouterTest : public basintwin::testing::TempDirTest {
 protected:
  void SetUp() override {
    core_ = std::make_unique<ServiceCore>(temp_path() / "data", engine_, analyzer_,
                                          local_executor_factory());
    core_->start();
  }
  std::unique_ptr<Router> router(RouterOptions options = {}) {
    if (options.catalog == nullptr) options.catalog = &catalog_;
    if (options.static_dir == "web-dashboard/dist") options.static_dir = temp_path() / "none";
    return std::make_unique<Router>(*core_, std::move(options));
  }
  // method and target as a session hands them over (the target parsed as a request's).
  HttpReply ask(Router& r, verb method, const std::string& target, const std::string& body = "") {
    const HttpTarget t = parse_target(target);
    return r.answer(method, t.path, t.query, body);
  }
  static json body_of(const HttpReply& reply) { return json::parse(reply.body); }

  testing::SineEngine engine_;
  testing::HalfSumAnalyzer analyzer_;
  BrokenCatalog catalog_;
  std::unique_ptr<ServiceCore> core_;
};

TEST_F(RouterTest, RoutesAnswerWithTheJsonMappingOfTheCoresRecords) {
  auto r = router();
  const HttpReply submitted =
      ask(*r, verb::post, "/api/v1/runs", json{{"specJson", sine_spec(0.2)}}.dump());
  ASSERT_EQ(submitted.status, 200) << submitted.body;
  EXPECT_EQ(submitted.content_type, "application/json");
  const json response = body_of(submitted);
  const std::string id = response.at("runs").at(0).at("id");  // int64 as a string
  EXPECT_EQ(response.at("runs").at(0).at("caseName"), "F11");
  EXPECT_EQ(response.at("runs").at(0).at("state"), "RUN_STATE_QUEUED");

  const json run = body_of(ask(*r, verb::get, "/api/v1/runs/" + id));
  EXPECT_EQ(run.at("id"), id);
  EXPECT_EQ(run.at("reusedFromRunId"), "0");  // every field printed, zeros included
  ASSERT_TRUE(wait_until([&] {
    return body_of(ask(*r, verb::get, "/api/v1/runs/" + id)).at("state") == "RUN_STATE_SUCCEEDED";
  }));
  const json listed = body_of(ask(*r, verb::get, "/api/v1/runs?state=succeeded&page_size=10"));
  ASSERT_EQ(listed.at("runs").size(), 1u);
  EXPECT_EQ(listed.at("runs").at(0).at("id"), id);
  EXPECT_EQ(listed.at("nextPageToken"), "");
  const json channels = body_of(ask(*r, verb::get, "/api/v1/runs/" + id + "/channels"));
  EXPECT_EQ(channels.at("channels").at(0).at("name"), "eta.WG1");
  const json series =
      body_of(ask(*r, verb::get, "/api/v1/runs/" + id + "/series?from=0.1&to=0.2&decimation=5"));
  ASSERT_EQ(series.at("series").size(), 1u);
  EXPECT_EQ(series.at("series").at(0).at("values").size(), 3u);  // 0.1, 0.15, 0.2
  // A percent-encoded path is decoded before it is routed.
  EXPECT_EQ(ask(*r, verb::get, "/api%2Fv1/runs/" + id).status, 200);
}

TEST_F(RouterTest, PathsAndMethodsTheApiLacksAre404NamingThem) {
  auto r = router();
  const HttpReply unknown = ask(*r, verb::get, "/api/v1/nothing");
  EXPECT_EQ(unknown.status, 404);
  EXPECT_EQ(body_of(unknown).at("code"), "NOT_FOUND");
  EXPECT_EQ(body_of(unknown).at("message"),
            "path = /api/v1/nothing: no such resource (see docs/server.md, HTTP API)");
  EXPECT_FALSE(body_of(unknown).contains("field"));
  EXPECT_EQ(ask(*r, verb::get, "/api/v2/runs").status, 404);
  const HttpReply put = ask(*r, verb::put, "/api/v1/runs");
  EXPECT_EQ(put.status, 404);
  EXPECT_EQ(body_of(put).at("message"), "method = PUT: /api/v1/runs does not take it");
  EXPECT_EQ(ask(*r, verb::get, "/api/v1/uploads").status, 404);
  EXPECT_EQ(ask(*r, verb::post, "/api/v1/compare").status, 404);
  EXPECT_EQ(ask(*r, verb::get, "/api/v1/runs/1:cancel").status, 404);
  // Outside /api/ are the dashboard's files; none are installed here.
  const HttpReply no_dashboard = ask(*r, verb::get, "/");
  EXPECT_EQ(no_dashboard.status, 404);
  EXPECT_NE(
      body_of(no_dashboard).at("message").get<std::string>().find("no dashboard is installed"),
      std::string::npos);
}

TEST_F(RouterTest, AQueryParameterThePathDoesNotTakeIsRefusedNamingIt) {
  auto r = router();
  const HttpReply typo = ask(*r, verb::get, "/api/v1/runs?sate=RUNNING");
  EXPECT_EQ(typo.status, 400);
  const json body = body_of(typo);
  EXPECT_EQ(body.at("code"), "INVALID_ARGUMENT");
  EXPECT_EQ(body.at("field"), "sate");
  EXPECT_EQ(body.at("message"),
            "sate = 'RUNNING': unknown query parameter; allowed: state, batch, case, page_size, "
            "page_token, order, before");
  const HttpReply none = ask(*r, verb::get, "/api/v1/runs/1?verbose=1");
  EXPECT_EQ(none.status, 400);
  EXPECT_EQ(body_of(none).at("message"),
            "verbose = '1': unknown query parameter; this path takes none");
  EXPECT_EQ(body_of(ask(*r, verb::get, "/api/v1/batches/1/decomposition?grup=1")).at("field"),
            "grup");
  EXPECT_EQ(body_of(ask(*r, verb::post, "/api/v1/pairs?x=1", "{}")).at("field"), "x");
}

TEST_F(RouterTest, ErrorsMapToTheirStatusAndAJsonBodyNamingTheField) {
  auto r = router();
  // The one mapping of the core's codes (docs/server.md, the HTTP error table).
  EXPECT_EQ(http_status_of(ErrorCode::kInvalidArgument), 400);
  EXPECT_EQ(http_status_of(ErrorCode::kUnauthenticated), 401);
  EXPECT_EQ(http_status_of(ErrorCode::kNotFound), 404);
  EXPECT_EQ(http_status_of(ErrorCode::kFailedPrecondition), 409);
  EXPECT_EQ(http_status_of(ErrorCode::kTooLarge), 413);
  EXPECT_EQ(http_status_of(ErrorCode::kResourceExhausted), 429);
  EXPECT_EQ(http_status_of(ErrorCode::kInternal), 500);

  const auto expect = [&](const HttpReply& reply, int status, const std::string& code,
                          const std::string& field, const std::string& fragment) {
    SCOPED_TRACE(reply.body);
    EXPECT_EQ(reply.status, status);
    EXPECT_EQ(reply.content_type, "application/json");
    const json body = body_of(reply);
    EXPECT_EQ(body.at("code"), code);
    if (field.empty()) {
      EXPECT_FALSE(body.contains("field"));
    } else {
      EXPECT_EQ(body.value("field", ""), field);
    }
    EXPECT_NE(body.at("message").get<std::string>().find(fragment), std::string::npos);
  };
  expect(ask(*r, verb::get, "/api/v1/runs/abc"), 400, "INVALID_ARGUMENT", "run_id",
         "run_id = 'abc': must be a positive integer id");
  expect(ask(*r, verb::get, "/api/v1/runs/4242"), 404, "NOT_FOUND", "", "4242");
  expect(ask(*r, verb::get, "/api/v1/runs?state=DONE"), 400, "INVALID_ARGUMENT", "state",
         "one of QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED");
  expect(ask(*r, verb::post, "/api/v1/runs", "{not json"), 400, "INVALID_ARGUMENT", "body",
         "the JSON mapping of basintwin.v1.SubmitRunRequest");
  expect(ask(*r, verb::post, "/api/v1/runs", R"({"spec": "{}"})"), 400, "INVALID_ARGUMENT", "spec",
         "unknown field of basintwin.v1.SubmitRunRequest; allowed: specJson");
  expect(ask(*r, verb::post, "/api/v1/pairs", json{{"baseSpecsJson", "x"}}.dump()), 400,
         "INVALID_ARGUMENT", "base_specs_json", "must be a list (a JSON array)");
  // The engine's field, as its spec check names it.
  expect(ask(*r, verb::post, "/api/v1/runs", json{{"specJson", sine_spec(-0.2)}}.dump()), 400,
         "INVALID_ARGUMENT", "wave.focus_amplitude", "wave.focus_amplitude = -0.2");
  expect(ask(*r, verb::get, "/api/v1/compare?a=1"), 400, "INVALID_ARGUMENT", "b", "give both");
  expect(ask(*r, verb::get, "/api/v1/runs/1/spectra?fmax=fast"), 400, "INVALID_ARGUMENT", "fmax",
         "must be a finite number [Hz]");
  // A finished run cannot be cancelled: 409.
  const std::string id =
      body_of(ask(*r, verb::post, "/api/v1/runs", json{{"specJson", sine_spec(0.1)}}.dump()))
          .at("runs")
          .at(0)
          .at("id");
  ASSERT_TRUE(wait_until([&] {
    return body_of(ask(*r, verb::get, "/api/v1/runs/" + id)).at("state") == "RUN_STATE_SUCCEEDED";
  }));
  expect(ask(*r, verb::post, "/api/v1/runs/" + id + ":cancel"), 409, "FAILED_PRECONDITION", "",
         "run " + id);
  // The catalogue's errors: a field of the case, an unknown name, and a bug (500, logged).
  expect(ask(*r, verb::post, "/api/v1/cases:validate", R"({"specJson": "{}"})"), 400,
         "INVALID_ARGUMENT", "wave.tp", "wave.tp = -1");
  expect(ask(*r, verb::get, "/api/v1/cases/F99"), 404, "NOT_FOUND", "name", "F11, F14");
  expect(ask(*r, verb::get, "/api/v1/cases"), 500, "INTERNAL", "", "internal error: catalogue bug");
  // No calibrations behind this router: their paths do not exist.
  expect(ask(*r, verb::get, "/api/v1/calibrations"), 404, "NOT_FOUND", "", "no such resource");
}

TEST_F(RouterTest, WithATokenEveryApiPathNeedsItAndTheDashboardsFilesDoNot) {
  std::filesystem::create_directories(temp_path() / "dist");
  std::ofstream(temp_path() / "dist" / "index.html") << "<html>dashboard</html>";
  auto r = router({.auth_token = kToken, .static_dir = temp_path() / "dist"});
  for (const std::string header :
       {"", "Bearer wrong", "Bearer 0123456789abcdef-secre", "Bearer 0123456789abcdef-secret!",
        "Basic abc", "0123456789abcdef-secret"}) {
    const auto refused = r->refuse("/api/v1/runs", header);
    ASSERT_TRUE(refused.has_value()) << "'" << header << "'";
    EXPECT_EQ(refused->status, 401);
    EXPECT_EQ(body_of(*refused).at("code"), "UNAUTHENTICATED");
    EXPECT_EQ(body_of(*refused).at("message").get<std::string>().find(kToken), std::string::npos);
    EXPECT_TRUE(r->refuse("/api/v1/events", header).has_value());
  }
  // RFC 7235: the scheme in any case, one or more spaces; the token exactly.
  for (const std::string header :
       {"Bearer 0123456789abcdef-secret", "bearer 0123456789abcdef-secret",
        "BEARER  0123456789abcdef-secret"}) {
    EXPECT_FALSE(r->refuse("/api/v1/runs", header).has_value()) << header;
  }
  // The dashboard's files load without it (the app shows its sign-in form).
  EXPECT_FALSE(r->refuse("/", "").has_value());
  EXPECT_FALSE(r->refuse("/index.html", "").has_value());
  const HttpReply page = ask(*r, verb::get, "/");
  EXPECT_EQ(page.status, 200);
  EXPECT_EQ(page.body, "<html>dashboard</html>");
  EXPECT_EQ(page.content_type, "text/html; charset=utf-8");
  EXPECT_EQ(ask(*r, verb::get, "/../secret").status, 400);
  EXPECT_EQ(body_of(ask(*r, verb::get, "/../secret")).at("field"), "path");
  EXPECT_EQ(ask(*r, verb::get, "/missing.js").status, 404);
  EXPECT_EQ(ask(*r, verb::post, "/").status, 404);
  // Without a token nothing is refused.
  EXPECT_FALSE(router()->refuse("/api/v1/runs", "").has_value());
}

TEST(RouterTarget, PathIsDecodedAndTheQuerySplitIntoParameters) {
  const HttpTarget t = parse_target("/api/v1/runs%2F1?case=F%2011&state=&x&channels=a,b");
  EXPECT_EQ(t.path, "/api/v1/runs/1");
  EXPECT_EQ(t.query, (Query{{"case", "F 11"}, {"state", ""}, {"x", ""}, {"channels", "a,b"}}));
  EXPECT_EQ(parse_target("/").path, "/");
  EXPECT_TRUE(parse_target("/api/v1/runs?").query.empty());
}

}  // namespace
}  // namespace basintwin::server
