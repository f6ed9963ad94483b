#include "server/calibration/param_path.hpp"

#include <cctype>
#include <stdexcept>

namespace basintwin::calibration {

using nlohmann::json;

namespace {

[[noreturn]] void bad_path(const std::string& text, const std::string& why) {
  throw std::invalid_argument("\"" + text + "\" is not a parameter path: " + why);
}

std::string type_name(const json& v) {
  if (v.is_object()) return "an object";
  if (v.is_array()) return "an array of " + std::to_string(v.size());
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_null()) return "null";
  return "a number";
}

std::string names_of(const json& array) {
  std::string out;
  for (const auto& e : array) {
    if (e.is_object() && e.contains("name") && e["name"].is_string())
      out += (out.empty() ? "" : ", ") + e["name"].get<std::string>();
  }
  return out.empty() ? "(no named elements)" : out;
}

bool is_damping_matrix(const std::vector<PathStep>& steps, std::size_t i) {
  return i == 1 && steps[0].key == "damping" && steps[0].index.empty() &&
         (steps[1].key == "linear" || steps[1].key == "quadratic");
}

// Walks the path. With create, missing keys are created (the last one as null, a damping
// matrix as six zeros); without, returns nullptr where the document leaves a value out.
json* walk(json& doc, const ParameterPath& path, bool create) {
  json* node = &doc;
  std::string where;  // the path resolved so far
  for (std::size_t i = 0; i < path.steps.size(); ++i) {
    const PathStep& step = path.steps[i];
    const bool last = i + 1 == path.steps.size();
    if (!node->is_object()) {
      throw std::invalid_argument("\"" + path.text +
                                  "\": " + (where.empty() ? "the floater" : where) + " is " +
                                  type_name(*node) + ", so it has no field \"" + step.key + "\"");
    }
    where += (where.empty() ? "" : ".") + step.key;
    auto it = node->find(step.key);
    if (it == node->end()) {
      const bool damping = is_damping_matrix(path.steps, i) ||
                           (i == 0 && step.key == "damping" && path.steps.size() > 1 &&
                            is_damping_matrix(path.steps, 1));
      const bool allowed =
          (last && step.index.empty()) || damping || (!last && step.index.empty() && i > 0);
      if (!allowed) {
        std::string keys;
        for (const auto& [k, v] : node->items()) keys += (keys.empty() ? "" : ", ") + k;
        throw std::invalid_argument("\"" + path.text + "\": " + where +
                                    " is not in the floater definition (its fields there: " + keys +
                                    ")");
      }
      if (!create) return nullptr;
      if (is_damping_matrix(path.steps, i)) {
        (*node)[step.key] = json::array({0.0, 0.0, 0.0, 0.0, 0.0, 0.0});
      } else if (last) {
        (*node)[step.key] = nullptr;
      } else {
        (*node)[step.key] = json::object();
      }
      it = node->find(step.key);
    }
    node = &*it;
    for (const auto& index : step.index) {
      if (!node->is_array()) {
        throw std::invalid_argument("\"" + path.text + "\": " + where + " is " + type_name(*node) +
                                    ", not an array");
      }
      if (const auto* n = std::get_if<std::size_t>(&index)) {
        if (*n >= node->size()) {
          throw std::invalid_argument("\"" + path.text + "\": " + where + "[" + std::to_string(*n) +
                                      "] is out of range: " + where + " has " +
                                      std::to_string(node->size()) + " elements");
        }
        where += '[';
        where += std::to_string(*n);
        where += ']';
        node = &(*node)[*n];
      } else {
        const std::string& name = std::get<std::string>(index);
        json* found = nullptr;
        for (auto& e : *node) {
          if (e.is_object() && e.contains("name") && e["name"] == name) {
            if (found != nullptr) {
              throw std::invalid_argument("\"" + path.text + "\": " + where +
                                          " has two elements named \"" + name +
                                          "\"; use a number index");
            }
            found = &e;
          }
        }
        if (found == nullptr) {
          throw std::invalid_argument("\"" + path.text + "\": " + where +
                                      " has no element named \"" + name +
                                      "\" (names: " + names_of(*node) + ")");
        }
        where += "[" + name + "]";
        node = found;
      }
    }
  }
  if (!node->is_number() && !node->is_null()) {
    throw std::invalid_argument("\"" + path.text + "\": " + where + " is " + type_name(*node) +
                                ", not a number (a path must end at one number)");
  }
  return node;
}

}  // namespace

ParameterPath parse_parameter_path(const std::string& text) {
  ParameterPath path;
  path.text = text;
  if (text.empty()) bad_path(text, "it is empty");
  std::size_t i = 0;
  while (i <= text.size()) {
    PathStep step;
    while (i < text.size() && text[i] != '.' && text[i] != '[') step.key += text[i++];
    if (step.key.empty())
      bad_path(text, "an empty field name at character " + std::to_string(i + 1));
    while (i < text.size() && text[i] == '[') {
      const std::size_t close = text.find(']', i);
      if (close == std::string::npos) bad_path(text, "a '[' without its ']'");
      std::string inside = text.substr(i + 1, close - i - 1);
      if (inside.empty()) bad_path(text, "an empty index []");
      bool digits = true;
      for (char c : inside) digits = digits && std::isdigit(static_cast<unsigned char>(c));
      if (digits) {
        if (inside.size() > 9) bad_path(text, "index " + inside + " is too large");
        step.index.emplace_back(static_cast<std::size_t>(std::stoul(inside)));
      } else {
        step.index.emplace_back(inside);
      }
      i = close + 1;
    }
    path.steps.push_back(step);
    if (i == text.size()) break;
    if (text[i] != '.') bad_path(text, "expected '.' or '[' at character " + std::to_string(i + 1));
    ++i;
    if (i == text.size()) bad_path(text, "it ends with '.'");
  }
  return path;
}

std::optional<double> read_parameter(const json& doc, const ParameterPath& path) {
  const json* node = walk(const_cast<json&>(doc), path, false);
  if (node == nullptr || node->is_null()) return std::nullopt;
  return node->get<double>();
}

void write_parameter(json& doc, const ParameterPath& path, double value) {
  json* node = walk(doc, path, true);
  *node = value;
}

}  // namespace basintwin::calibration
