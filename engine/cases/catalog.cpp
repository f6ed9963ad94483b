#include "engine/cases/catalog.hpp"

#include "engine/cases/explicit_fields.hpp"

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace basintwin::cases {
namespace data {
const std::map<std::string, std::string>& embedded_files();  // generated at build time
}

namespace {

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::filesystem::path> json_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json")
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// A catalogue file's JSON; a syntax error or a number JSON cannot hold (NaN, 1e999) names the
// file and the field.
nlohmann::json parse_json(const std::string& text, const std::string& source) {
  io::JsonText parsed = io::parse_json_text(text);
  if (!parsed.errors.empty()) throw std::runtime_error(source + ": " + io::messages(parsed.errors));
  return std::move(parsed.doc);
}

}  // namespace

void Catalog::add_basins_document(const std::string& text, const std::string& source) {
  auto parsed = parse_basin(parse_json(text, source));
  if (!parsed.ok()) throw std::runtime_error(source + ": " + parsed.message());
  if (find_basin(parsed.value->id) != nullptr) {
    throw std::runtime_error(source + ": basin id \"" + parsed.value->id + "\" is defined twice");
  }
  basins_.push_back(std::move(*parsed.value));
}

void Catalog::add_cases_document(const std::string& text, const std::string& source) {
  const nlohmann::json doc = parse_json(text, source);
  std::vector<nlohmann::json> entries;
  if (doc.is_object() && doc.contains("cases")) {
    for (const auto& [key, value] : doc.items()) {
      if (key != "cases" && key != "description") {
        throw std::runtime_error(source + ": unknown field \"" + key +
                                 "\" (a catalogue file has \"description\" and \"cases\")");
      }
    }
    if (!doc.at("cases").is_array())
      throw std::runtime_error(source + ": \"cases\" must be an array");
    for (const auto& c : doc.at("cases")) entries.push_back(c);
  } else {
    entries.push_back(doc);
  }
  const BasinLookup lookup = [this](const std::string& id) { return find_basin(id); };
  for (std::size_t i = 0; i < entries.size(); ++i) {
    // A case file in a catalogue directory may name data files relative to itself; the
    // built-in catalogue names none.
    const FileReader files =
        source.rfind("builtin ", 0) == 0
            ? FileReader{}
            : files_relative_to(std::filesystem::path(source).parent_path().string());
    auto parsed = parse_case(entries[i], lookup, files);
    if (!parsed.ok()) {
      throw std::runtime_error(source + ": case " + std::to_string(i) + ": " + parsed.message());
    }
    if (find_case(parsed.value->name) != nullptr) {
      throw std::runtime_error(source + ": case name \"" + parsed.value->name +
                               "\" is defined twice");
    }
    // The source document as the case's explicit form, when it stands on its own (names no
    // file); otherwise the resolved spec without its derived fields.
    nlohmann::json document = entries[i];
    if (!parse_case(document, lookup).ok())
      document = explicit_fields(to_json(*parsed.value), lookup);
    cases_.push_back(std::move(*parsed.value));
    documents_.push_back(std::move(document));
  }
}

const Catalog& Catalog::builtin() {
  static const Catalog catalog = [] {
    Catalog c;
    const auto& files = data::embedded_files();
    for (const auto& [name, text] : files) {
      if (name.rfind("basins/", 0) == 0) c.add_basins_document(text, "builtin " + name);
    }
    for (const auto& [name, text] : files) {
      if (name.rfind("cases/", 0) == 0) c.add_cases_document(text, "builtin " + name);
    }
    return c;
  }();
  return catalog;
}

Catalog Catalog::with_directory(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) {
    throw std::runtime_error("catalogue directory " + dir.string() + " does not exist");
  }
  Catalog c = builtin();
  for (const auto& file : json_files(dir / "basins"))
    c.add_basins_document(read_file(file), file.string());
  for (const auto& file : json_files(dir / "cases"))
    c.add_cases_document(read_file(file), file.string());
  return c;
}

const BasinSpec* Catalog::find_basin(const std::string& id) const {
  for (const auto& b : basins_) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

const CaseSpec* Catalog::find_case(const std::string& name) const {
  for (const auto& c : cases_) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

ParseResult<CaseSpec> Catalog::parse(const std::string& json_text, const FileReader& files) const {
  return parse_case_text(
      json_text, [this](const std::string& id) { return find_basin(id); }, files);
}

const nlohmann::json* Catalog::find_case_document(const std::string& name) const {
  for (std::size_t i = 0; i < cases_.size(); ++i) {
    if (cases_[i].name == name) return &documents_[i];
  }
  return nullptr;
}

std::string Catalog::case_names() const {
  std::string names;
  for (const auto& c : cases_) names += (names.empty() ? "" : ", ") + c.name;
  return names;
}

}  // namespace basintwin::cases
