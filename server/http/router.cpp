#include "server/http/router.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "server/api/convert.hpp"
#include "server/common/log.hpp"
#include "server/http/series_json.hpp"
#include "server/net/bearer.hpp"

namespace basintwin::server {

namespace http = boost::beast::http;

int http_status_of(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidArgument:
      return 400;
    case ErrorCode::kNotFound:
      return 404;
    case ErrorCode::kFailedPrecondition:
      return 409;
    case ErrorCode::kResourceExhausted:
      return 429;
    case ErrorCode::kTooLarge:
      return 413;
    case ErrorCode::kUnauthenticated:
      return 401;
    case ErrorCode::kInternal:
      return 500;
  }
  return 500;
}

namespace {

std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  std::string out;
  const auto status = google::protobuf::util::MessageToJsonString(message, &out, options);
  if (!status.ok())
    throw internal_error("JSON of " + message.GetTypeName() + ": " + std::string(status.message()));
  return out;
}

std::string json_value_text(const nlohmann::json& value) {
  const std::string text = value.dump();
  return text.size() > 80 ? text.substr(0, 77) + "..." : text;
}

// What protobuf's JSON parser does not name: a field the message does not have (named as
// the client spelled it, with the fields allowed) and a list field given something else
// (named by its proto name), in nested messages too ("sweep.tp_s"). Anything else is left to
// the parser.
void check_json_fields(const nlohmann::json& object, const google::protobuf::Descriptor& type,
                       const std::string& prefix) {
  if (!object.is_object() || type.full_name().starts_with("google.protobuf.")) return;
  for (const auto& [key, value] : object.items()) {
    const google::protobuf::FieldDescriptor* field = nullptr;
    for (int i = 0; i < type.field_count() && field == nullptr; ++i) {
      if (type.field(i)->name() == key || type.field(i)->json_name() == key) field = type.field(i);
    }
    if (field == nullptr) {
      std::string allowed;
      for (int i = 0; i < type.field_count(); ++i) {
        allowed += (i ? ", " : "") + type.field(i)->json_name();
      }
      throw invalid_argument(prefix + key, json_value_text(value),
                             "unknown field of " + type.full_name() + "; allowed: " + allowed);
    }
    const std::string name = prefix + field->name();
    if (value.is_null()) continue;
    if (field->is_map()) continue;
    if (field->is_repeated() && !value.is_array()) {
      throw invalid_argument(name, json_value_text(value), "must be a list (a JSON array)");
    }
    if (field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    if (field->is_repeated()) {
      for (std::size_t i = 0; i < value.size(); ++i) {
        check_json_fields(value[i], *field->message_type(), name + "[" + std::to_string(i) + "].");
      }
    } else {
      check_json_fields(value, *field->message_type(), name + ".");
    }
  }
}

void from_json(const std::string& body, google::protobuf::Message* message) {
  const std::string text = body.empty() ? "{}" : body;
  const auto parsed = nlohmann::json::parse(text, nullptr, false);
  if (!parsed.is_discarded()) check_json_fields(parsed, *message->GetDescriptor(), "");
  const auto status = google::protobuf::util::JsonStringToMessage(text, message);
  if (!status.ok()) {
    throw invalid_argument("body",
                           text.size() > 80 ? "'" + text.substr(0, 77) + "...'" : "'" + text + "'",
                           "the JSON mapping of " + message->GetTypeName() + " (" +
                               std::string(status.message()) + ")");
  }
}

std::string error_json(std::string_view code, const std::string& message,
                       const std::string& field) {
  nlohmann::json body{{"code", code}, {"message", message}};
  if (!field.empty()) body["field"] = field;
  return body.dump();
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string url_decode(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '+') {
      out += ' ';
    } else if (text[i] == '%' && i + 2 < text.size() && hex_digit(text[i + 1]) >= 0 &&
               hex_digit(text[i + 2]) >= 0) {
      out += static_cast<char>(hex_digit(text[i + 1]) * 16 + hex_digit(text[i + 2]));
      i += 2;
    } else {
      out += text[i];
    }
  }
  return out;
}

Query parse_query(std::string_view text) {
  Query query;
  while (!text.empty()) {
    const auto amp = text.find('&');
    const std::string_view pair = text.substr(0, amp);
    const auto eq = pair.find('=');
    if (!pair.empty()) {
      query[url_decode(pair.substr(0, eq))] =
          eq == std::string_view::npos ? "" : url_decode(pair.substr(eq + 1));
    }
    if (amp == std::string_view::npos) break;
    text.remove_prefix(amp + 1);
  }
  return query;
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, separator)) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

std::int64_t parse_id(std::string_view field, const std::string& text) {
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || value <= 0) {
    throw invalid_argument(field, "'" + text + "'", "must be a positive integer id");
  }
  return value;
}

// Refuses a query parameter the path does not take, naming it, its value and the ones the
// path takes (a typo such as ?sate=RUNNING would otherwise be ignored).
void allow_only(const Query& query, std::initializer_list<std::string_view> allowed) {
  for (const auto& [name, value] : query) {
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string list;
    for (const auto allowed_name : allowed) {
      list += (list.empty() ? "" : ", ") + std::string(allowed_name);
    }
    throw invalid_argument(
        name, "'" + value + "'",
        "unknown query parameter; " +
            (list.empty() ? std::string("this path takes none") : "allowed: " + list));
  }
}

std::optional<std::string> get(const Query& query, const std::string& name) {
  const auto it = query.find(name);
  if (it == query.end() || it->second.empty()) return std::nullopt;
  return it->second;
}

int parse_int(const Query& query, const std::string& name, int fallback) {
  const auto text = get(query, name);
  if (!text) return fallback;
  int value = 0;
  const auto [end, error] = std::from_chars(text->data(), text->data() + text->size(), value);
  if (error != std::errc() || end != text->data() + text->size()) {
    throw invalid_argument(name, "'" + *text + "'", "must be an integer");
  }
  return value;
}

std::optional<double> parse_double(const Query& query, const std::string& name,
                                   std::string_view unit = "[s]") {
  const auto text = get(query, name);
  if (!text) return std::nullopt;
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text->size() || !std::isfinite(value)) {
    throw invalid_argument(name, "'" + *text + "'", "must be a finite number " + std::string(unit));
  }
  return value;
}

std::optional<RunState> parse_state(const Query& query) {
  const auto text = get(query, "state");
  if (!text) return std::nullopt;
  std::string upper;
  for (char c : *text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::RunState state = v1::RUN_STATE_UNSPECIFIED;
  if (!v1::RunState_Parse(upper, &state) && !v1::RunState_Parse("RUN_STATE_" + upper, &state)) {
    throw invalid_argument("state", "'" + *text + "'",
                           "one of QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED");
  }
  return from_proto(state);
}

std::optional<BatchKind> parse_kind(const Query& query) {
  const auto text = get(query, "kind");
  if (!text) return std::nullopt;
  std::string upper;
  for (char c : *text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::BatchKind kind = v1::BATCH_KIND_UNSPECIFIED;
  if (!v1::BatchKind_Parse(upper, &kind) && !v1::BatchKind_Parse("BATCH_KIND_" + upper, &kind)) {
    throw invalid_argument("kind", "'" + *text + "'", "one of SINGLE, PAIR, FOUR_PHASE, SWEEP");
  }
  return from_proto(kind);
}

// true / false (also 1 / 0); absent: false.
bool parse_bool(const Query& query, const std::string& name) {
  const auto text = get(query, name);
  if (!text) return false;
  if (*text == "true" || *text == "1") return true;
  if (*text == "false" || *text == "0") return false;
  throw invalid_argument(name, "'" + *text + "'", "must be true or false");
}

// order=newest_first | oldest_first (also NEWEST_FIRST, LIST_ORDER_NEWEST_FIRST, any case).
ListOrder parse_order(const Query& query) {
  const auto text = get(query, "order");
  if (!text) return ListOrder::kOldestFirst;
  std::string upper;
  for (char c : *text) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  v1::ListOrder order = v1::LIST_ORDER_UNSPECIFIED;
  if (!v1::ListOrder_Parse(upper, &order) && !v1::ListOrder_Parse("LIST_ORDER_" + upper, &order)) {
    throw invalid_argument("order", "'" + *text + "'", "one of newest_first, oldest_first");
  }
  return from_proto(order);
}

ChannelWindow window_of(const Query& query) {
  ChannelWindow window;
  window.start_time = parse_double(query, "from");
  window.end_time = parse_double(query, "to");
  window.decimation = parse_int(query, "decimation", 1);
  return window;
}

// {"series": [SeriesChunk, ...]}: one chunk per channel holding all its (windowed,
// decimated) samples, in the JSON mapping of basintwin.v1.SeriesChunk (series_json.hpp).
template <typename Read>
std::string series_json(const std::vector<std::string>& names, Read read) {
  std::string out = "{\"series\":[";
  for (std::size_t i = 0; i < names.size(); ++i) {
    const Channel channel = read(names[i]);
    if (i > 0) out += ',';
    append_series_chunk_json(out, channel);
  }
  return out + "]}";
}

std::string_view content_type_of(const std::filesystem::path& file) {
  static const std::map<std::string, std::string_view> types{{".html", "text/html; charset=utf-8"},
                                                             {".js", "text/javascript"},
                                                             {".mjs", "text/javascript"},
                                                             {".css", "text/css"},
                                                             {".json", "application/json"},
                                                             {".svg", "image/svg+xml"},
                                                             {".png", "image/png"},
                                                             {".ico", "image/x-icon"},
                                                             {".woff2", "font/woff2"},
                                                             {".map", "application/json"},
                                                             {".txt", "text/plain; charset=utf-8"},
                                                             {".wasm", "application/wasm"}};
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

using Reply = HttpReply;

// The JSON API and static files: everything but the event stream. Throws ServiceError.
class Routes {
 public:
  Routes(ServiceCore& core, const RouterOptions& options) : core_(core), options_(options) {}

  Reply handle(http::verb method, const std::string& path, const Query& query,
               const std::string& body) {
    static const std::string prefix = "/api/v1/";
    if (!path.starts_with("/api/")) return static_file(method, path);
    if (!path.starts_with(prefix)) throw not_found_route(path);
    const std::vector<std::string> parts = split(path.substr(prefix.size()), '/');
    if (parts.empty()) throw not_found_route(path);
    const std::string& collection = parts[0];
    const bool get = method == http::verb::get;
    const bool post = method == http::verb::post;
    if (collection == "cases" || collection == "cases:validate") {
      allow_only(query, {});
      return cases(method, path, parts, body);
    }
    if (collection == "calibrations") return calibrations(method, path, parts, query, body);
    if (parts.size() == 2 && collection == "compare" && parts[1] == "decompositions") {
      if (!get) throw method_not_allowed(method, path);
      return {200, compare_decompositions(query)};
    }
    if (parts.size() == 1 && (collection == "delete" || collection == "prune")) {
      if (!post) throw method_not_allowed(method, path);
      allow_only(query, {});
      return {200, collection == "delete" ? delete_runs(body) : prune(body)};
    }
    if (parts.size() == 2 && method == http::verb::delete_ &&
        (collection == "runs" || collection == "batches")) {
      // DELETE /api/v1/runs/{id}, /api/v1/batches/{id} (?dry_run=true): Delete with one id.
      allow_only(query, {"dry_run"});
      DeleteRequest request;
      (collection == "runs" ? request.run_ids : request.batch_ids)
          .push_back(parse_id(collection == "runs" ? "run_id" : "batch_id", parts[1]));
      request.dry_run = parse_bool(query, "dry_run");
      v1::DeletionReport report;
      to_proto(core_.delete_runs(request), &report);
      return {200, to_json(report)};
    }
    if (parts.size() == 1) {
      if (collection == "compare" && get) return {200, compare(query)};
      if (collection == "uploads" && post) return {200, upload(query, body)};
      if (collection == "compare" || collection == "uploads") {
        throw method_not_allowed(method, path);
      }
      if (collection == "runs" && get) return {200, list_runs(query)};
      if (post) allow_only(query, {});
      if (collection == "runs" && post) return {200, submit_run(body)};
      if (collection == "pairs" && post) return {200, submit_pair(body)};
      if (collection == "sweeps" && post) return {200, submit_sweep(body)};
      if (collection == "batches" && get) return {200, list_batches(query)};
      if (collection == "runs" || collection == "pairs" || collection == "sweeps" ||
          collection == "batches") {
        throw method_not_allowed(method, path);
      }
      throw not_found_route(path);
    }
    std::string id_text = parts[1];
    const bool cancel = id_text.ends_with(":cancel");
    if (cancel) id_text.resize(id_text.size() - 7);
    if (collection == "runs") {
      const std::int64_t id = parse_id("run_id", id_text);
      if (parts.size() == 3 && parts[2] == "spectra") {
        allow_only(query, {"channels", "fmax"});
      } else if (parts.size() == 3 && parts[2] == "series") {
        allow_only(query, {"channels", "from", "to", "decimation"});
      } else {
        allow_only(query, {});
      }
      if (cancel && parts.size() == 2) {
        if (!post) throw method_not_allowed(method, path);
        v1::Run run;
        to_proto(core_.cancel_run(id), &run);
        return {200, to_json(run)};
      }
      if (!get) throw method_not_allowed(method, path);
      if (parts.size() == 2) {
        v1::Run run;
        to_proto(core_.get_run(id), &run);
        return {200, to_json(run)};
      }
      if (parts.size() == 3 && parts[2] == "channels") {
        v1::ListChannelsResponse response;
        for (const auto& info : core_.run_channels(id)) to_proto(info, response.add_channels());
        return {200, to_json(response)};
      }
      if (parts.size() == 3 && parts[2] == "spectra") {
        SpectraRequest spectra_request;
        spectra_request.run_id = id;
        return {200, spectra(spectra_request, query)};
      }
      if (parts.size() == 3 && parts[2] == "series") {
        const ChannelWindow window = window_of(query);
        std::vector<std::string> names = split(get_or(query, "channels"), ',');
        if (names.empty()) {
          for (const auto& info : core_.run_channels(id)) names.push_back(info.name);
        }
        return {200, series_json(names, [&](const std::string& name) {
                  return core_.read_run_channel(id, name, window);
                })};
      }
    } else if (collection == "batches") {
      const std::int64_t id = parse_id("batch_id", id_text);
      if (parts.size() == 3 && parts[2] == "decomposition") {
        allow_only(query, {"group"});
      } else if (parts.size() == 4 && parts[3] == "spectra") {
        allow_only(query, {"group", "channels", "fmax"});
      } else if (parts.size() == 4 && parts[3] == "series") {
        allow_only(query, {"group", "channels", "from", "to", "decimation"});
      } else {
        allow_only(query, {});
      }
      if (cancel && parts.size() == 2) {
        if (!post) throw method_not_allowed(method, path);
        v1::Batch batch;
        to_proto(core_.cancel_batch(id), &batch);
        return {200, to_json(batch)};
      }
      if (!get) throw method_not_allowed(method, path);
      if (parts.size() == 2) {
        v1::Batch batch;
        to_proto(core_.get_batch(id), &batch);
        return {200, to_json(batch)};
      }
      if (parts[2] == "decomposition" && parts.size() <= 4) {
        const int group = parse_int(query, "group", 0);
        if (parts.size() == 3) {
          v1::Decomposition decomposition;
          decomposition_to_proto(core_, id, group, &decomposition);
          return {200, to_json(decomposition)};
        }
        if (parts[3] == "spectra") {
          SpectraRequest spectra_request;
          spectra_request.batch_id = id;
          spectra_request.group_index = group;
          return {200, spectra(spectra_request, query)};
        }
        if (parts[3] == "series") {
          const ChannelWindow window = window_of(query);
          std::vector<std::string> names = split(get_or(query, "channels"), ',');
          if (names.empty()) {
            for (const auto& info : core_.decomposition_parts(id, group)) {
              names.push_back(info.name);
            }
          }
          return {200, series_json(names, [&](const std::string& name) {
                    return core_.read_decomposition_part(id, group, name, window);
                  })};
        }
      }
    }
    throw not_found_route(path);
  }

 private:
  static std::string get_or(const Query& query, const std::string& name) {
    return get(query, name).value_or("");
  }
  static ServiceError not_found_route(const std::string& path) {
    return ServiceError(ErrorCode::kNotFound,
                        "path = " + path + ": no such resource (see docs/server.md, HTTP API)");
  }
  static ServiceError method_not_allowed(http::verb method, const std::string& path) {
    // Not a ServiceError code of its own: the client asked for something the API lacks.
    return ServiceError(ErrorCode::kNotFound, "method = " + std::string(http::to_string(method)) +
                                                  ": " + path + " does not take it");
  }

  std::string list_runs(const Query& query) {
    allow_only(query, {"state", "batch", "case", "page_size", "page_token", "order", "before"});
    ListRunsRequest request;
    request.order = parse_order(query);
    if (auto before = get(query, "before")) request.filter.before_id = parse_id("before", *before);
    request.page_size = parse_int(query, "page_size", 0);
    request.page_token = get_or(query, "page_token");
    request.filter.state = parse_state(query);
    if (auto batch = get(query, "batch")) request.filter.batch_id = parse_id("batch", *batch);
    request.filter.case_name = get(query, "case");
    const RunPage page = core_.list_runs(request);
    v1::ListRunsResponse response;
    for (const auto& run : page.runs) to_proto(run, response.add_runs());
    response.set_next_page_token(page.next_page_token);
    return to_json(response);
  }

  std::string list_batches(const Query& query) {
    allow_only(query, {"state", "kind", "page_size", "page_token", "order", "before"});
    ListBatchesRequest request;
    request.order = parse_order(query);
    if (auto before = get(query, "before")) request.filter.before_id = parse_id("before", *before);
    request.page_size = parse_int(query, "page_size", 0);
    request.page_token = get_or(query, "page_token");
    request.filter.state = parse_state(query);
    request.filter.kind = parse_kind(query);
    const BatchPage page = core_.list_batches(request);
    v1::ListBatchesResponse response;
    for (const auto& batch : page.batches) to_proto(batch, response.add_batches());
    response.set_next_page_token(page.next_page_token);
    return to_json(response);
  }

  // The same request-to-core conversions as server/grpc/runs_service.cpp.
  std::string submit_run(const std::string& body) {
    v1::SubmitRunRequest request;
    from_json(body, &request);
    v1::SubmitResponse response;
    to_proto(core_.submit_run(from_proto(request)), &response);
    return to_json(response);
  }

  std::string submit_pair(const std::string& body) {
    v1::SubmitPairRequest request;
    from_json(body, &request);
    v1::SubmitResponse response;
    to_proto(core_.submit_pair(from_proto(request)), &response);
    return to_json(response);
  }

  std::string submit_sweep(const std::string& body) {
    v1::SubmitSweepRequest request;
    from_json(body, &request);
    v1::SubmitResponse response;
    to_proto(core_.submit_sweep(from_proto(request)), &response);
    return to_json(response);
  }

  // GET /api/v1/calibrations?state=&page_size=&page_token=, POST /api/v1/calibrations
  // (SubmitCalibrationRequest), GET /api/v1/calibrations/{id}?details=true,
  // POST /api/v1/calibrations/{id}:cancel (docs/calibration.md, "The server job").
  Reply calibrations(http::verb method, const std::string& path,
                     const std::vector<std::string>& parts, const Query& query,
                     const std::string& body) {
    if (options_.calibrations == nullptr) throw not_found_route(path);
    Calibrations& c = *options_.calibrations;
    if (parts.size() == 1) {
      if (method == http::verb::get) {
        allow_only(query, {"state", "page_size", "page_token"});
        const auto page = c.list(parse_state(query), parse_int(query, "page_size", 0),
                                 get_or(query, "page_token"));
        v1::ListCalibrationsResponse response;
        for (const auto& record : page.calibrations) to_proto(record, response.add_calibrations());
        response.set_next_page_token(page.next_page_token);
        return {200, to_json(response)};
      }
      if (method != http::verb::post) throw method_not_allowed(method, path);
      allow_only(query, {});
      v1::SubmitCalibrationRequest request;
      from_json(body, &request);
      v1::Calibration response;
      to_proto(c.submit(request.spec_json(), request.label()), &response);
      return {200, to_json(response)};
    }
    if (parts.size() != 2) throw not_found_route(path);
    std::string id_text = parts[1];
    const bool cancel = id_text.ends_with(":cancel");
    if (cancel) id_text.resize(id_text.size() - 7);
    const std::int64_t id = parse_id("calibration_id", id_text);
    v1::Calibration response;
    if (cancel) {
      if (method != http::verb::post) throw method_not_allowed(method, path);
      allow_only(query, {});
      to_proto(c.cancel(id), &response);
      return {200, to_json(response)};
    }
    if (method != http::verb::get) throw method_not_allowed(method, path);
    allow_only(query, {"details"});
    const std::string details = get_or(query, "details");
    if (!details.empty() && details != "true" && details != "false") {
      throw invalid_argument("details", "'" + details + "'", "true or false");
    }
    to_proto(c.get(id, details == "true"), &response);
    return {200, to_json(response)};
  }

  // GET /api/v1/cases, GET /api/v1/cases/{name}, POST /api/v1/cases:validate.
  Reply cases(http::verb method, const std::string& path, const std::vector<std::string>& parts,
              const std::string& body) {
    if (options_.catalog == nullptr) {
      throw ServiceError(ErrorCode::kNotFound,
                         "path = " + path + ": this server has no case catalogue");
    }
    const CatalogSource& catalog = *options_.catalog;
    if (parts.size() == 1 && parts[0] == "cases:validate") {
      if (method != http::verb::post) throw method_not_allowed(method, path);
      v1::ValidateCaseRequest request;
      from_json(body, &request);
      v1::ValidateCaseResponse response;
      to_proto(catalog.validate(request.spec_json()), &response);
      return {200, to_json(response)};
    }
    if (parts[0] != "cases" || parts.size() > 2) throw not_found_route(path);
    if (method != http::verb::get) throw method_not_allowed(method, path);
    if (parts.size() == 1) {
      v1::ListCasesResponse response;
      to_proto(catalog.list(), &response);
      return {200, to_json(response)};
    }
    const auto entry = catalog.get(parts[1]);
    if (!entry) throw unknown_case(catalog, parts[1]);
    v1::GetCaseResponse response;
    to_proto(*entry, &response);
    return {200, to_json(response)};
  }

  // GET /api/v1/compare?a=ID&b=ID&channels=a,b&from=&to=
  std::string compare(const Query& query) {
    allow_only(query, {"a", "b", "channels", "from", "to"});
    CompareRequest request;
    const auto a = get(query, "a");
    const auto b = get(query, "b");
    if (!a || !b) {
      throw invalid_argument(a ? "b" : "a", "missing",
                             "give both runs: /api/v1/compare?a=REFERENCE_ID&b=ID");
    }
    request.run_a = parse_id("a", *a);
    request.run_b = parse_id("b", *b);
    request.channels = split(get_or(query, "channels"), ',');
    request.from_s = parse_double(query, "from");
    request.to_s = parse_double(query, "to");
    v1::CompareRunsResponse response;
    for (const auto& comparison : core_.compare_runs(request)) {
      to_proto(comparison, response.add_comparisons());
    }
    return to_json(response);
  }

  // GET /api/v1/compare/decompositions?a=BATCH&a_group=N&b=BATCH&b_group=N&parts=a,b&from=
  //     &to=&series=true&decimation=N
  std::string compare_decompositions(const Query& query) {
    allow_only(query,
               {"a", "a_group", "b", "b_group", "parts", "from", "to", "series", "decimation"});
    const auto a = get(query, "a");
    const auto b = get(query, "b");
    if (!a || !b) {
      throw invalid_argument(a ? "b" : "a", "missing",
                             "give both batches: /api/v1/compare/decompositions?a=BATCH&b=BATCH "
                             "(a_group, b_group: their groups, default 0)");
    }
    DecompositionCompareRequest request;
    request.batch_a = parse_id("a", *a);
    request.batch_b = parse_id("b", *b);
    request.group_a = parse_int(query, "a_group", 0);
    request.group_b = parse_int(query, "b_group", 0);
    request.parts = split(get_or(query, "parts"), ',');
    request.from_s = parse_double(query, "from");
    request.to_s = parse_double(query, "to");
    request.include_series = parse_bool(query, "series");
    request.decimation = parse_int(query, "decimation", 1);
    v1::CompareDecompositionsResponse response;
    for (const auto& part : core_.compare_decompositions(request)) {
      to_proto(part, response.add_parts());
    }
    return to_json(response);
  }

  // POST /api/v1/delete (DeleteRequest) and POST /api/v1/prune (PruneRequest).
  std::string delete_runs(const std::string& body) {
    v1::DeleteRequest request;
    from_json(body, &request);
    v1::DeletionReport report;
    to_proto(core_.delete_runs(from_proto(request)), &report);
    return to_json(report);
  }
  std::string prune(const std::string& body) {
    v1::PruneRequest request;
    from_json(body, &request);
    v1::DeletionReport report;
    to_proto(core_.prune(from_proto(request)), &report);
    return to_json(report);
  }

  // POST /api/v1/uploads?case=LABEL&phase=DEG&batch=ID&group=N&kind=PAIR with a CSV body.
  std::string upload(const Query& query, const std::string& body) {
    allow_only(query, {"case", "phase", "batch", "group", "kind"});
    UploadRequest request;
    request.case_name = get_or(query, "case");
    request.phase_deg = parse_double(query, "phase", "[deg]").value_or(0.0);
    if (const auto batch = get(query, "batch")) request.batch_id = parse_id("batch", *batch);
    request.group_index = parse_int(query, "group", 0);
    request.new_batch_kind = parse_kind(query).value_or(BatchKind::kSingle);
    const UploadResult result = core_.upload_measured_csv(std::move(request), body);
    v1::UploadResponse response;
    to_proto(result.run, response.mutable_run());
    to_proto(result.batch, response.mutable_batch());
    return to_json(response);
  }

  // ?channels=a,b&fmax=HZ of the spectra paths.
  std::string spectra(SpectraRequest request, const Query& query) {
    request.channels = split(get_or(query, "channels"), ',');
    request.max_frequency_hz = parse_double(query, "fmax", "[Hz]").value_or(0.0);
    v1::SpectraResponse response;
    for (const auto& spectrum : core_.spectra(request)) to_proto(spectrum, response.add_spectra());
    return to_json(response);
  }

  Reply static_file(http::verb method, const std::string& path) {
    std::error_code error;
    if (!std::filesystem::is_directory(options_.static_dir, error)) {
      throw ServiceError(ErrorCode::kNotFound, "path = " + path + ": no dashboard is installed (" +
                                                   options_.static_dir.string() +
                                                   " does not exist); the JSON API is " +
                                                   "under /api/v1/");
    }
    if (method != http::verb::get) {
      throw method_not_allowed(method, path);
    }
    std::filesystem::path relative;
    for (const auto& part : split(path, '/')) {
      if (part == "..") {
        throw invalid_argument("path", "'" + path + "'", "must not contain '..'");
      }
      relative /= part;
    }
    std::filesystem::path file = options_.static_dir / relative;
    if (std::filesystem::is_directory(file, error)) file /= "index.html";
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ServiceError(ErrorCode::kNotFound, "path = " + path + ": no such file");
    std::stringstream content;
    content << in.rdbuf();
    return {200, content.str(), std::string(content_type_of(file))};
  }

  ServiceCore& core_;
  const RouterOptions& options_;
};

}  // namespace

HttpTarget parse_target(std::string_view target) {
  const auto question = target.find('?');
  HttpTarget out;
  out.path = url_decode(target.substr(0, question));
  if (question != std::string_view::npos) out.query = parse_query(target.substr(question + 1));
  return out;
}

std::string message_json(const google::protobuf::Message& message) { return to_json(message); }

std::vector<std::string> split_list(const std::string& text, char separator) {
  return split(text, separator);
}

std::int64_t parse_query_id(std::string_view field, const std::string& text) {
  return parse_id(field, text);
}

void allow_only_parameters(const Query& query, std::initializer_list<std::string_view> allowed) {
  allow_only(query, allowed);
}

std::optional<std::string> query_value(const Query& query, const std::string& name) {
  return get(query, name);
}

struct Router::Impl {
  Impl(ServiceCore& core, RouterOptions options_in)
      : options(std::move(options_in)), routes(core, options) {}
  RouterOptions options;
  Routes routes;
};

Router::Router(ServiceCore& core, RouterOptions options)
    : impl_(std::make_unique<Impl>(core, std::move(options))) {}

Router::~Router() = default;

std::optional<HttpReply> Router::refuse(const std::string& path,
                                        std::string_view authorization) const {
  // The dashboard's own files (the app, no data) load without the token, so that it can
  // show its sign-in form; everything under /api/ (data, events) needs it.
  if (!impl_->options.auth_token || !path.starts_with("/api/") ||
      bearer_matches(std::string(authorization), *impl_->options.auth_token)) {
    return std::nullopt;
  }
  return error_reply(ServiceError(ErrorCode::kUnauthenticated,
                                  "authorization = missing or wrong: send "
                                  "'Authorization: Bearer <token>' (the scheme in any case)"));
}

HttpReply Router::answer(http::verb method, const std::string& path, const Query& query,
                         const std::string& body) {
  try {
    return impl_->routes.handle(method, path, query, body);
  } catch (const ServiceError& e) {
    return error_reply(e);
  } catch (const std::exception& e) {
    log_line("http", std::string("internal error: ") + e.what());
    return error_reply(internal_error(std::string("internal error: ") + e.what()));
  }
}

HttpReply Router::error_reply(const ServiceError& error) {
  return {http_status_of(error.code()),
          error_body(to_string(error.code()), error.what(), error.field()), "application/json"};
}

std::string error_body(std::string_view code, const std::string& message,
                       const std::string& field) {
  return error_json(code, message, field);
}

}  // namespace basintwin::server
