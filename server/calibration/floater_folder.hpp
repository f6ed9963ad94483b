// Floaters by id from a folder (docs/calibration.md, "Using the calibrated floater"): every
// *.json in it is a floater definition (docs/floater.md), registered under its "id", so that a
// case can name a calibrated floater (`"floater": "tetrasub-1to40-cal"`) as it names a
// built-in. Ids that clash with a built-in or with another file of the folder are refused.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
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

namespace basintwin::calibration {

// The floaters a server knows by id beyond the built-ins (docs/calibration.md, "The server
// job"): those of a read-only folder (serve --floaters DIR) and those fitted by the server's
// calibrations, saved as files in a folder of their own (DATA_DIR/floaters), so they are
// known again after a restart. Thread-safe.
// An id a registry can save as a file name: 1 to 100 of A-Z a-z 0-9 . _ -, not starting with
// a dot.
bool is_saveable_floater_id(const std::string& id);

class FloaterRegistry {
 public:
  // Reads both folders (folder: none when empty; saved_dir when it exists: the first save
  // creates it). Throws
  // std::runtime_error as read_floater_folder does, and for an id both folders have.
  FloaterRegistry(const std::filesystem::path& folder, const std::filesystem::path& saved_dir);

  // The definition of a floater by id; nullopt for a built-in or an unknown id.
  std::optional<nlohmann::json> find(const std::string& id) const;
  // Where the id is taken: "a built-in floater", "the floater file F (--floaters)", "the
  // fitted floater F"; "" when free.
  std::string taken(const std::string& id) const;
  // Every id known here, comma-separated ("" when none).
  std::string ids() const;
  // Saves a fitted floater as saved_dir/<id>.json (written to a temporary file, then renamed)
  // and registers it, replacing a floater saved under that id before. Throws
  // std::runtime_error for a built-in id, an id of the --floaters folder, a definition the
  // floater reader refuses, or a file that cannot be written.
  void save(const std::string& id, nlohmann::json definition);

 private:
  mutable std::mutex mutex_;
  FloaterFolder folder_;  // empty dir: none
  FloaterFolder saved_;
};

}  // namespace basintwin::calibration
