// The typed decomposition summary (basintwin.v1.DecompositionSummary) from the summary JSON
// the server stores for each decomposition (the analyzer's summary_json, written by
// server/bridge/summary_json.cpp in the shape `basintwin-server decompose --summary` writes).
#pragma once

#include <string>

#include "basintwin/v1/runs.pb.h"

namespace basintwin::server {

// Fills out from the stored JSON text. Read leniently, as the store keeps summaries written
// by every earlier version: a key that is missing or of another type leaves its field at
// the default (0, "", false, absent), a null number (JSON's stand-in for NaN and
// infinities) is NaN, or absent for the optional fields (ratio_to_odd, the free packet's
// arrival, envelope and delay). Text that is not a JSON object, or an object without
// "channels" (a test analyzer's own shape), leaves out empty.
void summary_from_json(const std::string& text, v1::DecompositionSummary* out);

}  // namespace basintwin::server
