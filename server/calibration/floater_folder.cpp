#include "server/calibration/floater_folder.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "engine/floaters/catalog.hpp"
#include "engine/floaters/floater_parser.hpp"

namespace basintwin::calibration {

using nlohmann::json;

const FloaterFolder::Entry* FloaterFolder::find(const std::string& id) const {
  auto it = by_id.find(id);
  return it == by_id.end() ? nullptr : &it->second;
}

std::string FloaterFolder::ids() const {
  std::string s;
  for (const auto& [id, e] : by_id) s += (s.empty() ? "" : ", ") + id;
  return s.empty() ? "none" : s;
}

FloaterFolder read_floater_folder(const std::filesystem::path& dir) {
  FloaterFolder folder;
  folder.dir = dir;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw std::runtime_error("--floaters " + dir.string() + ": not a folder");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  }
  if (ec) throw std::runtime_error("--floaters " + dir.string() + ": " + ec.message());
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    const json doc = json::parse(text.str(), nullptr, false);
    const std::string where = "--floaters: " + file.string();
    if (doc.is_discarded() || !doc.is_object()) {
      throw std::runtime_error(where +
                               ": not a JSON object (a floater definition, docs/floater.md)");
    }
    const auto parsed = floaters::parse_floater(doc, "floater");
    if (!parsed.ok()) {
      std::string m = where + ": not a valid floater definition:";
      for (const auto& e : parsed.errors) m += "\n  " + e.message();
      throw std::runtime_error(m);
    }
    const std::string id = parsed.value->id;
    if (id.empty()) throw std::runtime_error(where + ": the definition has no \"id\"");
    if (floaters::find_builtin_floater(id) != nullptr) {
      throw std::runtime_error(where + ": id \"" + id +
                               "\" is a built-in floater's; a floater of the folder needs its own "
                               "id (built-ins: " +
                               floaters::builtin_floater_ids() + ")");
    }
    if (const auto* other = folder.find(id)) {
      throw std::runtime_error(where + ": id \"" + id + "\" is also the id of " +
                               other->file.string() +
                               "; every floater of the folder needs its own");
    }
    folder.by_id[id] = {file, doc};
  }
  return folder;
}

namespace {

void resolve_one(json& c, const FloaterFolder& folder, const std::string& field) {
  if (!c.is_object()) return;
  auto it = c.find("floater");
  if (it == c.end() || !it->is_string()) return;
  const std::string id = it->get<std::string>();
  if (floaters::find_builtin_floater(id) != nullptr) return;
  const auto* e = folder.find(id);
  if (e == nullptr) {
    throw std::runtime_error(field + " = \"" + id + "\" is not allowed: a built-in floater id (" +
                             floaters::builtin_floater_ids() + ") or one of the floaters in " +
                             folder.dir.string() + " (" + folder.ids() + ")");
  }
  *it = e->document;
}

}  // namespace

void resolve_floater_ids(json& case_doc, const FloaterFolder& folder) {
  if (case_doc.is_object() && case_doc.contains("cases") && case_doc["cases"].is_array()) {
    auto& list = case_doc["cases"];
    for (std::size_t i = 0; i < list.size(); ++i)
      resolve_one(list[i], folder, "cases[" + std::to_string(i) + "].floater");
    return;
  }
  resolve_one(case_doc, folder, "floater");
}

}  // namespace basintwin::calibration

namespace basintwin::calibration {

FloaterRegistry::FloaterRegistry(const std::filesystem::path& folder,
                                 const std::filesystem::path& saved_dir) {
  if (!folder.empty()) folder_ = read_floater_folder(folder);
  // The saved folder is made by the first save: a server that is refused at start (a bad
  // option) leaves its data directory untouched.
  std::error_code ec;
  if (std::filesystem::is_directory(saved_dir, ec)) {
    saved_ = read_floater_folder(saved_dir);
  } else {
    saved_.dir = saved_dir;
  }
  for (const auto& [id, entry] : saved_.by_id) {
    if (const auto* other = folder_.find(id)) {
      throw std::runtime_error("--floaters: " + other->file.string() + ": id \"" + id +
                               "\" is also the id of the fitted floater " + entry.file.string() +
                               "; rename one of them (every floater id names one floater)");
    }
  }
}

std::optional<json> FloaterRegistry::find(const std::string& id) const {
  std::lock_guard lock(mutex_);
  if (const auto* e = folder_.find(id)) return e->document;
  if (const auto* e = saved_.find(id)) return e->document;
  return std::nullopt;
}

std::string FloaterRegistry::taken(const std::string& id) const {
  if (floaters::find_builtin_floater(id) != nullptr) return "a built-in floater";
  std::lock_guard lock(mutex_);
  if (const auto* e = folder_.find(id))
    return "the floater file " + e->file.string() + " (--floaters)";
  if (const auto* e = saved_.find(id)) return "the fitted floater " + e->file.string();
  return "";
}

std::string FloaterRegistry::ids() const {
  std::lock_guard lock(mutex_);
  std::string s;
  for (const auto* f : {&folder_, &saved_}) {
    for (const auto& [id, e] : f->by_id) s += (s.empty() ? "" : ", ") + id;
  }
  return s;
}

bool is_saveable_floater_id(const std::string& id) {
  if (id.empty() || id.size() > 100 || id[0] == '.') return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

void FloaterRegistry::save(const std::string& id, json definition) {
  if (!is_saveable_floater_id(id)) {
    throw std::runtime_error("floater id \"" + id +
                             "\" cannot name a file: 1 to 100 of A-Z a-z 0-9 . _ -, not starting "
                             "with a dot");
  }
  if (floaters::find_builtin_floater(id) != nullptr) {
    throw std::runtime_error("floater id \"" + id + "\" is a built-in floater's");
  }
  definition["id"] = id;
  const auto parsed = floaters::parse_floater(definition, "floater");
  if (!parsed.ok()) {
    throw std::runtime_error("the fitted floater \"" + id +
                             "\" is not a valid definition: " + parsed.errors.front().message());
  }
  std::lock_guard lock(mutex_);
  if (const auto* e = folder_.find(id)) {
    throw std::runtime_error("floater id \"" + id + "\" is the floater file " + e->file.string() +
                             "'s (--floaters)");
  }
  std::error_code ec;
  std::filesystem::create_directories(saved_.dir, ec);
  if (ec) throw std::runtime_error("cannot create " + saved_.dir.string() + ": " + ec.message());
  const auto file = saved_.dir / (id + ".json");
  const auto tmp = saved_.dir / ("." + id + ".json.tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << definition.dump(2) << "\n";
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot write " + file.string() + ": " + ec.message());
  saved_.by_id[id] = {file, std::move(definition)};
}

}  // namespace basintwin::calibration
