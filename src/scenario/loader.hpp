#pragma once
// Internal to the scenario loader: the Loader every part's loader file reads its keys through
// (raw tree, overrides, key checks against the key table of keys.cpp, typed access with
// defaults, problems at their key's position), and the part loaders that load.cpp's build()
// calls in order. The part files:
//   load.cpp              the driver: build() calls the parts in order; load_scenario(_text)
//   loader.cpp            parsing (TOML/JSON -> tree with positions), the Loader's key checks
//   load_timing.cpp       sample_rate_hz, duration, record.*, the run's size
//   load_plant.cpp        plant.*, actuator.*, the discretised plant and its size
//   load_disturbance.cpp  disturbance.*
//   load_sensor_side.cpp  sensor.*, runout.*, flutter.*, metrics.*
//   load_controllers.cpp  [controllers.*] and [blocks.*] (load_lti.cpp: lti blocks, plug-in)
//   load_events.cpp       [[events]]
//   load_runs.cpp         [[runs]] and loading every run of a file
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "detail.hpp"
#include "smlc/scenario/keys.hpp"
#include "smlc/scenario/scenario.hpp"

namespace smlc::scenario::detail {

namespace fs = std::filesystem;
using json = nlohmann::json;

bool starts_with(std::string_view s, std::string_view p);
/// A name as a message shows it: quoted, control characters and bad UTF-8 escaped.
std::string quoted_name(const std::string& name);
/// The same without the quotes (a name inside a dotted key).
std::string shown_name(const std::string& name);

/// Where an override came from: the command line (--set) or a run's `set` in the file.
struct Origin {
  std::string file = "--set";
  int line = 0, column = 0;
};

class Loader {
 public:
  Loader(std::string label, fs::path base_dir)
      : label_(std::move(label)), base_(std::move(base_dir)) {}

  std::vector<ScenarioProblem> problems;
  json tree = json::object();
  Positions pos;
  detail::Raw raw;  // scalar values as the user wrote them (file or --set)

  /// The value of a given key as the user wrote it (else as value_text prints it).
  [[nodiscard]] std::string shown(const std::string& key) const {
    if (auto it = raw.find(key); it != raw.end()) return it->second;
    const json* v = find(key);
    return v ? value_text(*v) : "";
  }
  /// The same for a value find() does not reach (an entry of [[events]] or [[runs]]).
  [[nodiscard]] std::string shown(const std::string& key, const json& v) const {
    if (auto it = raw.find(key); it != raw.end()) return it->second;
    return value_text(v);
  }

  void add(const std::string& key, const std::string& value, const std::string& message,
           Problem::Severity sev = Problem::Severity::kError);

  void set_run(const std::string& name) { run_ = name; }

  void apply_override(const std::string& kv, const Origin& origin = {});

  void check_keys(const json& node, const std::string& path);

  // --- typed access (defaults for absent or bad keys)
  [[nodiscard]] const json* find(const std::string& key) const;
  [[nodiscard]] bool given(const std::string& key) const { return find(key) != nullptr; }
  [[nodiscard]] bool usable(const std::string& key) const { return given(key) && !bad_.count(key); }
  double num(const std::string& key, double def) const {
    return usable(key) ? find(key)->get<double>() : def;
  }
  std::int64_t integer(const std::string& key, std::int64_t def) const {
    return usable(key) ? find(key)->get<std::int64_t>() : def;
  }
  bool boolean(const std::string& key, bool def) const {
    return usable(key) ? find(key)->get<bool>() : def;
  }
  std::string str(const std::string& key, const std::string& def) const {
    return usable(key) ? find(key)->get<std::string>() : def;
  }
  template <typename T>
  std::vector<T> list(const std::string& key, std::vector<T> def) const {
    return usable(key) ? find(key)->get<std::vector<T>>() : def;
  }
  Matrix matrix(const std::string& key, bool& ok);
  void mark_bad(const std::string& key) { bad_.insert(key); }
  [[nodiscard]] bool is_bad(const std::string& key) const { return bad_.count(key) > 0; }
  [[nodiscard]] const std::string& label() const { return label_; }
  [[nodiscard]] const fs::path& base() const { return base_; }

 private:
  void unknown(const std::string& full, const std::string& value, const std::string& what);

  void check_range(const KeySpec& spec, const std::string& key, const json& v);

  // [[events]] / [[runs]]: an array of tables, each checked against the events[].KEY /
  // runs[].KEY entries of the key table (messages name events[i].KEY, i from 1).
  void check_array_of_tables(const std::string& name, const json& v);

  std::string label_;
  fs::path base_;
  std::map<std::string, Origin> overridden_;
  std::set<std::string> bad_;
  std::string run_;
};

// The loader as the part loaders' files see it (detail::LoaderAccess).
// The loader as the part loaders' files see it (detail::LoaderAccess).
class Access final : public LoaderAccess {
 public:
  explicit Access(Loader& l) : l_(l) {}
  [[nodiscard]] const json* usable(const std::string& key) const override {
    return l_.usable(key) ? l_.find(key) : nullptr;
  }
  [[nodiscard]] bool given(const std::string& key) const override { return l_.given(key); }
  void add(const std::string& key, const std::string& value, const std::string& message,
           Problem::Severity severity) override {
    l_.add(key, value, message, severity);
    l_.mark_bad(key);
  }
  [[nodiscard]] const fs::path& base() const override { return l_.base(); }

 private:
  Loader& l_;
};

/// The Loader behind the interface of load_sensor_side.cpp (detail::KeyAccess).
KeyAccess key_access(Loader& L);

// --- the parts, in the order build() calls them (each reports its problems through L)

/// disturbance.* (load_disturbance.cpp): the values only; check_disturbance reports.
void read_disturbance(Loader& L, Scenario& s);
/// sensor.* (load_sensor_side.cpp).
void read_sensor(Loader& L, Scenario& s);
/// sample_rate_hz, record.*, duration_s / duration_periods (load_timing.cpp); needs
/// s.disturbance.f0_hz.
void build_timing(Loader& L, Scenario& s);
/// The cross-key rules of disturbance.* (load_disturbance.cpp).
void check_disturbance(Loader& L, const Scenario& s);
/// plant.* and actuator.* (load_plant.cpp).
void build_plant(Loader& L, Scenario& s);
/// [blocks.*] and [controllers.*] with their rules (load_controllers.cpp).
void build_controllers(Loader& L, Scenario& s);
/// Sizes of the run, checked before anything is allocated for it (load_timing.cpp). Returns
/// false when one is beyond its limit.
bool check_run_size(Loader& L, const Scenario& s);
/// [[events]] (load_events.cpp).
void build_events(Loader& L, Scenario& s);
/// [[runs]] (load_runs.cpp).
void build_runs(Loader& L, Scenario& s);
/// The discretised plant's state count from the configuration alone (load_plant.cpp).
bool check_plant_size(Loader& L, const Scenario& s);
/// The discretised plant's rules (state count, D = 0) (load_plant.cpp). Returns false when
/// one fails.
bool check_discrete_plant(Loader& L, const StateSpace& pd);
/// The plant discretised at the controller rate fs (load_plant.cpp).
StateSpace controller_rate_plant(const Scenario& s);
/// The closed loop of each controller's feedback part on the plant (load_controllers.cpp).
void check_closed_loops(Loader& L, const Scenario& s);
/// A --run: applies the named [[runs]] entry's `set` to L (load_runs.cpp). Returns false (with
/// the problem in `problems`) when the file has no run of that name.
bool apply_run(Loader& L, const std::string& run, const std::string& file_label,
               std::vector<ScenarioProblem>& problems);

}  // namespace smlc::scenario::detail
