// Floaters by id from a folder (docs/calibration.md, "Using the calibrated floater"): every
// *.json in it is a floater definition (docs/floater.md), registered under its "id", so that a
// case can name a calibrated floater (`"floater": "tetrasub-1to40-cal"`) as it names a
// built-in. Ids that clash with a built-in or with another file of the folder are refused.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <string>

namespace basintwin::calibration {

struct FloaterFolder {
  std::filesystem::path dir;
  struct Entry {
    std::filesystem::path file;
    nlohmann::json document;  // as written
  };
  std::map<std::string, Entry> by_id;
  const Entry* find(const std::string& id) const;
  std::string ids() const;  // comma-separated, for messages
};

// Reads DIR/*.json (not its subfolders). Throws std::runtime_error naming the folder or the
// file and what is wrong: not a folder, a file that is not JSON, a definition the floater
// reader refuses (its errors), a missing id, an id of a built-in floater, an id two files share.
FloaterFolder read_floater_folder(const std::filesystem::path& dir);

// A case document whose "floater" is a string naming a floater of the folder gets that
// definition inline; a built-in id is left as it is. In {"cases": [...]} every case is
// resolved. Throws std::runtime_error for an id that is neither ("floater = \"x\" is not
// allowed: a built-in floater id (...) or one of the floaters in DIR (...)").
void resolve_floater_ids(nlohmann::json& case_doc, const FloaterFolder& folder);

}  // namespace basintwin::calibration
