#include "core/json_fields.h"

#include <cmath>

#include "core/error.h"

namespace dimkit {
using nlohmann::json;

std::string JsonTypeName(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

JsonFields::JsonFields(const json& j, std::string file, std::string prefix)
    : j_(j), file_(std::move(file)), prefix_(std::move(prefix)) {
  DIMKIT_REQUIRE(j.is_object(), file_, ": ", prefix_.empty() ? "top level" : "field '" + prefix_ + "'",
                 ": expected an object, got ", JsonTypeName(j));
}

bool JsonFields::Has(const std::string& key) {
  seen_.insert(key);
  return j_.contains(key) && !j_.at(key).is_null();
}

const json& JsonFields::Get(const std::string& key) {
  seen_.insert(key);
  DIMKIT_REQUIRE(j_.contains(key), file_, ": field '", Name(key), "' is missing");
  return j_.at(key);
}

double JsonFields::Number(const std::string& key) {
  const json& v = Get(key);
  DIMKIT_REQUIRE(v.is_number(), file_, ": field '", Name(key), "': expected a number, got ", JsonTypeName(v));
  const double d = v.get<double>();
  DIMKIT_REQUIRE(std::isfinite(d), file_, ": field '", Name(key), "': not a finite number");
  return d;
}

double JsonFields::Positive(const std::string& key) {
  const double d = Number(key);
  DIMKIT_REQUIRE(d > 0, file_, ": field '", Name(key), "': expected a positive number, got ", d);
  return d;
}

int JsonFields::PositiveInt(const std::string& key) {
  const json& v = Get(key);
  DIMKIT_REQUIRE(v.is_number_integer() && v.get<int64_t>() > 0 && v.get<int64_t>() < (1 << 30), file_, ": field '",
                 Name(key), "': expected a positive integer, got ", v.dump());
  return v.get<int>();
}

int JsonFields::Int(const std::string& key) {
  const json& v = Get(key);
  DIMKIT_REQUIRE(v.is_number_integer() && v.get<int64_t>() > -(int64_t(1) << 31) &&
                     v.get<int64_t>() < (int64_t(1) << 31),
                 file_, ": field '", Name(key), "': expected an integer, got ", v.dump());
  return v.get<int>();
}

std::string JsonFields::String(const std::string& key) {
  const json& v = Get(key);
  DIMKIT_REQUIRE(v.is_string(), file_, ": field '", Name(key), "': expected a string, got ", JsonTypeName(v));
  return v.get<std::string>();
}

std::vector<double> JsonFields::Numbers(const std::string& key, size_t n) {
  const json& v = Get(key);
  DIMKIT_REQUIRE(v.is_array() && v.size() == n, file_, ": field '", Name(key), "': expected an array of ", n,
                 " numbers");
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    DIMKIT_REQUIRE(v[i].is_number() && std::isfinite(v[i].get<double>()), file_, ": field '", Name(key), "[", i,
                   "]': expected a number, got ", JsonTypeName(v[i]));
    out.push_back(v[i].get<double>());
  }
  return out;
}

void JsonFields::Finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it)
    DIMKIT_REQUIRE(seen_.count(it.key()), file_, ": unknown field '", Name(it.key()), "' (misspelt? see formats.md)");
}

}  // namespace dimkit
