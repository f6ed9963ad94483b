// Conversions between the core's records and requests and the basintwin.v1 messages, in
// both directions: the one mapping both transports use (gRPC and the HTTP/JSON gateway), so
// a field is read and written the same way whichever way it arrives.
#pragma once

#include "basintwin/v1/calibration.pb.h"
#include "basintwin/v1/catalog.pb.h"
#include "basintwin/v1/runs.pb.h"
#include "server/core/calibrations.hpp"
#include "server/core/catalog_source.hpp"
#include "server/core/service.hpp"

namespace basintwin::server {

v1::RunState to_proto(RunState state);
v1::BatchKind to_proto(BatchKind kind);
void to_proto(const RunRecord& run, v1::Run* out);
void to_proto(const BatchRecord& batch, v1::Batch* out);
void to_proto(const ChannelInfo& info, v1::ChannelInfo* out);
void to_proto(const DecompositionRecord& record, const std::vector<ChannelInfo>& parts,
              v1::Decomposition* out);
void to_proto(const SubmitResult& result, v1::SubmitResponse* out);
void to_proto(const SpectrumOutput& spectrum, v1::Spectrum* out);
void to_proto(const ChannelComparison& comparison, v1::ChannelComparison* out);
// The core's requests from the submissions' and the comparison's messages (0 for unset
// from_s / to_s; the phases unset: the core's default pair).
SubmitRunRequest from_proto(const v1::SubmitRunRequest& request);
SubmitPairRequest from_proto(const v1::SubmitPairRequest& request);
SubmitSweepRequest from_proto(const v1::SubmitSweepRequest& request);
CompareRequest from_proto(const v1::CompareRunsRequest& request);
// The core's request from CompareDecompositionsRequest (0 for unset from_s / to_s and
// decimation).
DecompositionCompareRequest from_proto(const v1::CompareDecompositionsRequest& request);
void to_proto(const PartComparison& part, v1::PartComparison* out);
DeleteRequest from_proto(const v1::DeleteRequest& request);
// INVALID_ARGUMENT naming states[i] for RUN_STATE_UNSPECIFIED or an unknown value.
PruneRequest from_proto(const v1::PruneRequest& request);
void to_proto(const DeletionReport& report, v1::DeletionReport* out);

// The catalogue's records.
void to_proto(const CaseSummary& summary, v1::CaseSummary* out);
void to_proto(const std::vector<CaseSummary>& rows, v1::ListCasesResponse* out);
void to_proto(const CatalogCase& entry, v1::GetCaseResponse* out);
void to_proto(const ValidatedCase& validated, v1::ValidateCaseResponse* out);
// A decomposition as GetDecomposition answers: its record, and its parts when SUCCEEDED.
void decomposition_to_proto(ServiceCore& core, std::int64_t batch_id, int group_index,
                            v1::Decomposition* out);

// A calibration; its result, history, floater and curves when the record carries them (read
// with details). Progress from the record's progress JSON (unknown keys ignored).
void to_proto(const CalibrationRecord& record, v1::Calibration* out);

// std::nullopt for the UNSPECIFIED values (a filter that matches everything).
std::optional<RunState> from_proto(v1::RunState state);
std::optional<BatchKind> from_proto(v1::BatchKind kind);
// UNSPECIFIED is oldest first (the order of clients that ask for none).
ListOrder from_proto(v1::ListOrder order);

}  // namespace basintwin::server
