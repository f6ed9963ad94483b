#include "server/core/listing.hpp"

#include <algorithm>
#include <optional>

#include "server/core/errors.hpp"

namespace basintwin::server {

RunRecord existing_run(Store& store, std::int64_t run_id) {
  auto run = store.get_run(run_id);
  if (!run) throw not_found("run", run_id);
  return std::move(*run);
}

BatchRecord existing_batch(Store& store, std::int64_t batch_id) {
  auto batch = store.get_batch(batch_id);
  if (!batch) throw not_found("batch", batch_id);
  return std::move(*batch);
}

namespace {

char token_letter(char list, ListOrder order) {
  return order == ListOrder::kNewestFirst ? static_cast<char>(list - 'a' + 'A') : list;
}

void check_before_id(const std::optional<std::int64_t>& before_id) {
  if (before_id && *before_id <= 0) {
    throw invalid_argument("before_id", std::to_string(*before_id),
                           "must be an id > 0 (only ids below it are listed), or unset");
  }
}

}  // namespace

std::string encode_page_token(char list, ListOrder order, std::int64_t last_id) {
  std::string token = std::to_string(last_id);
  token.insert(token.begin(), token_letter(list, order));
  return token;
}

std::int64_t decode_page_token(const std::string& token, char list, ListOrder order) {
  if (token.empty()) return 0;
  const bool well_formed =
      token.size() > 1 && token.size() < 20 &&
      (token[0] == list || token[0] == token_letter(list, ListOrder::kNewestFirst)) &&
      std::all_of(token.begin() + 1, token.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!well_formed) {
    throw invalid_argument("page_token", "'" + token.substr(0, 40) + "'",
                           "must be empty or a next_page_token returned by the same list call");
  }
  if (token[0] != token_letter(list, order)) {
    const bool token_newest = token[0] != list;
    throw invalid_argument("page_token", "'" + token.substr(0, 40) + "'",
                           std::string("was returned for order ") +
                               (token_newest ? "newest_first" : "oldest_first") +
                               "; ask for the next page in that order, or start again without a "
                               "page_token");
  }
  return std::stoll(token.substr(1));
}

int Listing::page_size(int requested) const {
  if (requested == 0) return options_.default_page_size;
  if (requested < 0 || requested > options_.max_page_size) {
    throw invalid_argument("page_size", std::to_string(requested),
                           "must be in [1, " + std::to_string(options_.max_page_size) +
                               "], or 0 for the default of " +
                               std::to_string(options_.default_page_size));
  }
  return requested;
}

RunPage Listing::list_runs(const ListRunsRequest& request) {
  const int size = page_size(request.page_size);
  const std::int64_t past = decode_page_token(request.page_token, 'r', request.order);
  check_before_id(request.filter.before_id);
  if (request.filter.batch_id && !store_.get_batch(*request.filter.batch_id)) {
    // An empty list would read as "the batch has no runs"; a batch always has some.
    throw ServiceError(
        ErrorCode::kNotFound,
        "batch_id = " + std::to_string(*request.filter.batch_id) + ": no batch with that id",
        "batch_id");
  }
  RunPage page;
  page.runs = store_.list_runs(request.filter, past, size + 1, request.order);
  if (static_cast<int>(page.runs.size()) > size) {
    page.runs.resize(size);
    page.next_page_token = encode_page_token('r', request.order, page.runs.back().id);
  }
  return page;
}

BatchPage Listing::list_batches(const ListBatchesRequest& request) {
  const int size = page_size(request.page_size);
  const std::int64_t past = decode_page_token(request.page_token, 'b', request.order);
  check_before_id(request.filter.before_id);
  BatchPage page;
  page.batches = store_.list_batches(request.filter, past, size + 1, request.order);
  if (static_cast<int>(page.batches.size()) > size) {
    page.batches.resize(size);
    page.next_page_token = encode_page_token('b', request.order, page.batches.back().id);
  }
  return page;
}

}  // namespace basintwin::server
