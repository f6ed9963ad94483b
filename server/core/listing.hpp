// Records by id and lists of them, in pages: runs and batches as the store holds them, with
// the page tokens of ListRuns and ListBatches (docs/server.md, "Paging").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "server/core/service_options.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

// The stored record; NOT_FOUND naming the id when there is none.
RunRecord existing_run(Store& store, std::int64_t run_id);
BatchRecord existing_batch(Store& store, std::int64_t batch_id);

struct ListRunsRequest {
  RunFilter filter = {};
  // 0: the default page size.
  int page_size = 0;
  // Empty for the first page, else next_page_token of the previous page (of the same order).
  std::string page_token = {};
  // Oldest first (id order, the default of clients that ask for no order) or newest first.
  ListOrder order = ListOrder::kOldestFirst;
};
struct RunPage {
  std::vector<RunRecord> runs = {};
  // Empty on the last page.
  std::string next_page_token = {};
};

struct ListBatchesRequest {
  BatchFilter filter = {};
  int page_size = 0;
  std::string page_token = {};
  ListOrder order = ListOrder::kOldestFirst;
};
struct BatchPage {
  std::vector<BatchRecord> batches = {};
  std::string next_page_token = {};
};

// A page token: a letter for the list and its order ('r' runs oldest first, 'R' newest
// first; 'b', 'B' for batches) and the last id of the page. decode_page_token returns 0 for
// an empty token and refuses (INVALID_ARGUMENT, field page_token) a malformed one or one of
// another list or order.
std::string encode_page_token(char list, ListOrder order, std::int64_t last_id);
std::int64_t decode_page_token(const std::string& token, char list, ListOrder order);

class Listing {
 public:
  Listing(Store& store, const ServiceOptions& options) : store_(store), options_(options) {}

  RunPage list_runs(const ListRunsRequest& request);
  BatchPage list_batches(const ListBatchesRequest& request);

 private:
  int page_size(int requested) const;

  Store& store_;
  const ServiceOptions& options_;
};

}  // namespace basintwin::server
