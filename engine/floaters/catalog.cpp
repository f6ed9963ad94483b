#include "engine/floaters/catalog.hpp"

#include <map>
#include <stdexcept>

#include "engine/floaters/floater_parser.hpp"

namespace basintwin::floaters {
namespace data {
const std::map<std::string, std::string>& embedded_files();  // generated at build time
}

const std::vector<FloaterSpec>& builtin_floaters() {
  static const std::vector<FloaterSpec> floaters = [] {
    std::vector<FloaterSpec> out;
    for (const auto& [name, text] : data::embedded_files()) {
      nlohmann::json doc;
      try {
        doc = nlohmann::json::parse(text);
      } catch (const nlohmann::json::parse_error& e) {
        throw std::runtime_error("floaters/data/" + name + ": invalid JSON: " + e.what());
      }
      auto parsed = parse_floater(doc, "floater");
      if (!parsed.ok()) throw std::runtime_error("floaters/data/" + name + ": " + parsed.message());
      out.push_back(std::move(*parsed.value));
    }
    return out;
  }();
  return floaters;
}

const FloaterSpec* find_builtin_floater(const std::string& id) {
  for (const auto& f : builtin_floaters()) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

std::optional<std::string> builtin_floater_text(const std::string& id) {
  for (const auto& [name, text] : data::embedded_files()) {
    const auto doc = nlohmann::json::parse(text, nullptr, false);
    if (doc.is_object() && doc.contains("id") && doc["id"] == id) return text;
  }
  return std::nullopt;
}

std::string builtin_floater_ids() {
  std::string out;
  for (const auto& f : builtin_floaters()) out += (out.empty() ? "" : ", ") + f.id;
  return out;
}

}  // namespace basintwin::floaters
