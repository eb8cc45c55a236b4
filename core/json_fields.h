// The one strict reader of dimkit's JSON inputs (scene manifests, camera files, model.json):
// every accessor names the file and the field in its errors, and Finish() rejects keys nobody
// asked for, so that a misspelt option never passes silently. (sim/synth_options keeps its own
// table, which writes the options back as well as reading them; it rejects unknown keys too.)
#pragma once

#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dimkit {

// "null", "a number", "an object"...: what an error says was found.
std::string JsonTypeName(const nlohmann::json& j);

class JsonFields {
 public:
  // InputError unless `j` is an object. `prefix` names it inside the file ("" at top level).
  JsonFields(const nlohmann::json& j, std::string file, std::string prefix);

  std::string Name(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  // True when present and not null; the key counts as known either way.
  bool Has(const std::string& key);
  // The value; InputError when missing.
  const nlohmann::json& Get(const std::string& key);
  double Number(const std::string& key);    // finite
  double Positive(const std::string& key);  // finite, > 0
  int PositiveInt(const std::string& key);  // 1 .. 2^30
  int Int(const std::string& key);          // any int
  std::string String(const std::string& key);
  std::vector<double> Numbers(const std::string& key, size_t n);  // exactly n finite numbers
  // Keys that are known but not read (records kept for people, such as a model's training log).
  void Allow(const std::string& key) { seen_.insert(key); }
  // InputError naming the first key that no accessor asked for.
  void Finish() const;
  const std::string& File() const { return file_; }

 private:
  const nlohmann::json& j_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> seen_;
};

}  // namespace dimkit
