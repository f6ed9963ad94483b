// The case catalogue: the basins and cases shipped with the engine (data/ in this folder,
// compiled in), optionally extended by a directory of the user's own JSON files.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "engine/cases/case_parser.hpp"
#include "engine/cases/case_spec.hpp"

namespace basintwin::cases {

class Catalog {
 public:
  // The shipped catalogue. Throws std::runtime_error if a shipped file is invalid (a build
  // defect, caught by the tests).
  static const Catalog& builtin();

  // The shipped catalogue plus every *.json under dir/basins and dir/cases (a case file
  // holds one case object or {"cases": [...]}). Errors name the file and the field.
  static Catalog with_directory(const std::filesystem::path& dir);

  const std::vector<BasinSpec>& basins() const { return basins_; }
  const std::vector<CaseSpec>& cases() const { return cases_; }

  const BasinSpec* find_basin(const std::string& id) const;
  const CaseSpec* find_case(const std::string& name) const;
  // The case as its catalogue file writes it (only the fields the catalogue fixes; the schema
  // derives the rest), or nullptr when unknown. A user catalogue's case that names data files
  // gives its resolved spec with the derived fields left out (explicit_fields.hpp) instead.
  const nlohmann::json* find_case_document(const std::string& name) const;

  // Parses a user case against this catalogue's basins.
  // Files the case names are read with `files` (none: file fields are errors).
  ParseResult<CaseSpec> parse(const std::string& json_text, const FileReader& files = {}) const;

  // Comma-separated case names, for error messages.
  std::string case_names() const;

 private:
  void add_basins_document(const std::string& text, const std::string& source);
  void add_cases_document(const std::string& text, const std::string& source);

  std::vector<BasinSpec> basins_;
  std::vector<CaseSpec> cases_;
  std::vector<nlohmann::json> documents_;  // documents_[i] is the source of cases_[i]
};

}  // namespace basintwin::cases
