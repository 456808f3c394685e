#include "relay/cli/json_config.hpp"

#include <cmath>
#include <fstream>

#include "relay/cli/cli.hpp"

namespace relay::cli {

JsonConfig::JsonConfig(nlohmann::json object, std::string path)
    : object_(std::move(object)), path_(std::move(path)) {
  if (!object_.is_object()) {
    throw UsageError("config" + (path_.empty() ? "" : " " + path_) + ": expected a JSON object");
  }
}

JsonConfig JsonConfig::from_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw UsageError("config " + file.string() + ": cannot be read");
  try {
    return JsonConfig(nlohmann::json::parse(in));
  } catch (const nlohmann::json::parse_error& e) {
    throw UsageError("config " + file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

void JsonConfig::fail(const std::string& key, const std::string& what) const {
  throw UsageError("config key \"" + path_ + key + "\": " + what);
}

bool JsonConfig::has(const std::string& key) const {
  return object_.contains(key);
}

const nlohmann::json* JsonConfig::find(const std::string& key) {
  used_.insert(key);
  const auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

int JsonConfig::get_int(const std::string& key, int fallback, int min, int max) {
  const nlohmann::json* v = find(key);
  if (v == nullptr) return fallback;
  if (!v->is_number_integer()) fail(key, "expected an integer");
  const auto x = v->get<long long>();
  if (x < min || x > max) {
    fail(key,
         std::to_string(x) + " is outside " + std::to_string(min) + ".." + std::to_string(max));
  }
  return static_cast<int>(x);
}

double JsonConfig::get_double(const std::string& key, double fallback, double min, double max) {
  const nlohmann::json* v = find(key);
  if (v == nullptr) return fallback;
  if (!v->is_number()) fail(key, "expected a number");
  const double x = v->get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    fail(key, v->dump() + " is outside " + nlohmann::json(min).dump() + ".." +
                  nlohmann::json(max).dump());
  }
  return x;
}

bool JsonConfig::get_bool(const std::string& key, bool fallback) {
  const nlohmann::json* v = find(key);
  if (v == nullptr) return fallback;
  if (!v->is_boolean()) fail(key, "expected true or false");
  return v->get<bool>();
}

std::string JsonConfig::get_string(const std::string& key, const std::string& fallback) {
  const nlohmann::json* v = find(key);
  if (v == nullptr) return fallback;
  if (!v->is_string()) fail(key, "expected a string");
  return v->get<std::string>();
}

std::vector<int> JsonConfig::get_int_list(const std::string& key, const std::vector<int>& fallback,
                                          int min, int max) {
  const nlohmann::json* v = find(key);
  if (v == nullptr) return fallback;
  if (!v->is_array()) fail(key, "expected a list of integers");
  std::vector<int> out;
  for (const auto& item : *v) {
    if (!item.is_number_integer()) fail(key, "expected a list of integers");
    const auto x = item.get<long long>();
    if (x < min || x > max) {
      fail(key,
           std::to_string(x) + " is outside " + std::to_string(min) + ".." + std::to_string(max));
    }
    out.push_back(static_cast<int>(x));
  }
  return out;
}

JsonConfig JsonConfig::section(const std::string& key) {
  const nlohmann::json* v = find(key);
  if (v == nullptr) return JsonConfig(nlohmann::json::object(), path_ + key + ".");
  if (!v->is_object()) fail(key, "expected an object");
  return JsonConfig(*v, path_ + key + ".");
}

void JsonConfig::finish() const {
  for (const auto& [key, value] : object_.items()) {
    if (used_.count(key) == 0) fail(key, "unknown key");
  }
}

}  // namespace relay::cli
