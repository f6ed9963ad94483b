// Reading and validating case and basin definitions from JSON with the engine's JSON reader
// (engine/io/json_reader.hpp). Every problem is reported as a FieldError naming the field (a
// JSON path such as "wave.tp"), the value found and what is allowed; unknown fields are
// errors, never ignored. All problems of a document are reported together: read errors
// (wrong type, missing, NaN or 1e400 in the text) and range errors alike; a rule that needs a
// field in error stays silent rather than add a derived error.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/cases/case_spec.hpp"
#include "engine/io/json_reader.hpp"

namespace basintwin::cases {

// The engine's JSON reader's error and result (engine/io/json_reader.hpp): a FieldError names
// the field (a JSON path such as "wave.tp"), the value as written and what is allowed;
// message() reads "wave.tp = -1 is not allowed: 0 < tp <= 30 s".
using io::FieldError;
template <typename T>
using ParseResult = io::ParseResult<T>;

// Looks up a basin by id (the catalogue's basins); nullptr when unknown.
using BasinLookup = std::function<const BasinSpec*(const std::string& id)>;

// Reads a data file that a case names (a prescribed-motion table, wave components, a
// measured record) and returns its text; throws std::runtime_error when it cannot. The
// engine does no I/O: the caller decides what a path means (`simulate --spec` reads it
// relative to the case file). Without a reader a file field is an error that asks for the
// table inline (specs submitted to the server: the server cannot read a client's files).
using FileReader = std::function<std::string(const std::string& path)>;

// A reader for callers that do I/O (the offline tools): a relative path is taken relative to
// `base_dir` (the case file's folder), an absolute one as it is. Throws std::runtime_error
// naming the resolved path when the file cannot be read.
FileReader files_relative_to(const std::string& base_dir);

ParseResult<BasinSpec> parse_basin(const nlohmann::json& doc);

// Parses and validates one case. The "basin" field is either a catalogue id (resolved with
// lookup) or an inline basin object. Defaults are filled in (docs/cases.md lists them).
// Files named by the case are read with `files` and their contents resolved into the spec
// (the canonical text holds the tables, not the paths).
ParseResult<CaseSpec> parse_case(const nlohmann::json& doc, const BasinLookup& lookup,
                                 const FileReader& files = {});

// Same from JSON text; malformed JSON is reported as an error on field "(document)", and a
// number JSON cannot hold (NaN, Infinity, 1e400) as an error on its field.
ParseResult<CaseSpec> parse_case_text(const std::string& text, const BasinLookup& lookup,
                                      const FileReader& files = {});

// Checks a case built in code (or modified after parsing) against the same rules.
std::vector<FieldError> validate_case(const CaseSpec& spec);

// The canonical JSON of a resolved case: every field explicit (defaults filled in, basin
// inline, phase in [0, 360)), keys sorted, so equal specs have equal canonical text;
// parse_case(to_json(spec)) gives spec back. A free-driver case has no "driver" key, so the
// canonical text of every case written before driver modes existed is unchanged.
nlohmann::json to_json(const CaseSpec& spec);
nlohmann::json to_json(const BasinSpec& basin);
std::string canonical_text(const CaseSpec& spec);

}  // namespace basintwin::cases
