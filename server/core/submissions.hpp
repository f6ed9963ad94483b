// Submissions: a run, a pair or four-phase set of phase twins, or a sweep, validated by the
// engine, checked against the admission limits, answered from a stored result when an
// identical canonical spec ran on the same engine version (unless fresh), and written to the
// store as one batch. Publishing the new records and queueing the runs is the caller's
// (ServiceCore), so that this room only prepares and stores.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/interfaces.hpp"
#include "server/core/phases.hpp"
#include "server/core/service_options.hpp"
#include "server/storage/store.hpp"

namespace basintwin::server {

struct SubmitRunRequest {
  // The case spec as JSON (the schema of docs/cases.md).
  std::string spec_json = {};
  // Run again even when an identical spec has a stored result.
  bool fresh = false;
  std::string label = {};
};

struct SubmitPairRequest {
  // One or more base cases; each becomes one group of phase twins.
  std::vector<std::string> base_specs_json = {};
  // kPairPhases or kFourPhases.
  std::vector<double> phases_deg = kPairPhases;
  bool fresh = false;
  std::string label = {};
};

struct SubmitSweepRequest {
  std::string base_spec_json = {};
  // Factors on the focus amplitude A [-]; spreading angles sigma_theta [deg]; peak periods
  // Tp [s]. An empty list keeps the base value; at least one list must be non-empty.
  std::vector<double> steepness_scales = {};
  std::vector<double> spreading_deg = {};
  std::vector<double> tp_s = {};
  std::vector<double> phases_deg = kPairPhases;
  bool fresh = false;
  std::string label = {};
};

// A stored submission: the new batch and how many of its runs were answered from stored
// results.
struct StoredSubmission {
  BatchRecord batch;
  int reused_runs = 0;
};

// Floaters a case may name by id beyond the engine's built-ins: the definition's JSON text,
// nullopt for an id it does not know. Must be safe for concurrent calls.
using FloaterLookup = std::function<std::optional<std::string>(const std::string& id)>;

class Submissions {
 public:
  Submissions(Store& store, RunEngine& engine, const ServiceOptions& options)
      : store_(store), engine_(engine), options_(options) {}

  void set_floater_lookup(FloaterLookup lookup) { floater_lookup_ = std::move(lookup); }

  StoredSubmission submit_run(const SubmitRunRequest& request);
  StoredSubmission submit_pair(const SubmitPairRequest& request);
  StoredSubmission submit_sweep(const SubmitSweepRequest& request);

 private:
  StoredSubmission store_batch(const NewBatch& batch, std::vector<NewRun> runs, bool fresh);
  // A submitted case as a JSON object (parse_spec). Text that is not JSON goes to the engine
  // first, whose reader names the field of a NaN, an Infinity or a 1e400 (JSON has none of
  // them); when the engine names no field, parse_spec's error stands.
  nlohmann::json parse_case(const std::string& text, std::string_view field) const;
  NewRun prepare_run(const nlohmann::json& spec, int group_index, const std::string& case_name,
                     std::string_view field);
  // A variant of `base` (a sweep combination at one phase): the engine applies the edits and
  // lets the fields its schema derives follow them.
  NewRun prepare_variant(const nlohmann::json& base, const std::vector<SpecEdit>& edits,
                         double phase_deg, int group_index, const std::string& case_name,
                         std::string_view field);
  NewRun finish_run(NewRun run, const std::function<std::string()>& canonicalize,
                    std::string_view field);
  // Refuses a run whose estimated cost passes max_run_samples or max_run_bytes.
  void admit(const std::string& canonical_spec, std::string_view field) const;
  // The spec with a floater named by a lookup id inline (unchanged otherwise), so that a
  // stored run's spec carries its floater.
  nlohmann::json with_named_floater(const nlohmann::json& spec) const;

  Store& store_;
  RunEngine& engine_;
  const ServiceOptions& options_;
  FloaterLookup floater_lookup_;
};

}  // namespace basintwin::server
