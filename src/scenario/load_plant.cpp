// Scenario keys plant.* and actuator.*: the plant (built-in, ss, tf or a file), its delay, and
// the plant discretised at the simulator's rate with its size rules. Called by load.cpp's
// build(); the keys are in the key table (keys.cpp).
#include <cmath>
#include <stdexcept>

#include "loader.hpp"
#include "smlc/io/files.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/plant/ieej.hpp"
#include "smlc/scenario/limits.hpp"

namespace smlc::scenario {

StateSpace discrete_plant(const Scenario& s) {
  const PlantConfig& p = s.plant;
  const double fs = s.sample_rate_hz * p.substeps;
  const double dt = 1.0 / fs;
  if (p.type == "vcm" || p.type == "vcm_rigid" || p.type == "ieej_v1") {
    PlantOptions o;
    o.vcm = p.vcm;
    o.delay = p.delay_model;
    o.pade_order = p.pade_order;
    o.delay_convention = parse_delay_convention(p.delay_convention);
    o.ieej_case = p.ieej_case;
    if (p.type != "ieej_v1") return builtin_plant_discrete(p.type, fs, o);
    // Positions are um in a scenario; the benchmark's plant gives tracks.
    StateSpace tracks = builtin_plant_discrete(p.type, fs, o);
    return StateSpace(tracks.A(), tracks.B(), tracks.C() * ieej::kTrackPitchUm,
                      tracks.D() * ieej::kTrackPitchUm, tracks.dt());
  }
  StateSpace cont;
  if (p.a.size() > 0 || p.type == "ss") {
    cont = StateSpace(p.a, p.b, p.c, p.d, p.dt_s);
  } else {
    cont = ss(TransferFunction(p.num, p.den, p.dt_s));
  }
  if (cont.is_discrete()) {
    if (std::abs(cont.dt() - dt) > 1e-12 * dt) {
      throw std::invalid_argument(
          "plant.dt_s = " + format_value(cont.dt()) +
          ": must be 0 (continuous) or 1/(sample_rate_hz x substeps) = " + format_value(dt) + " s");
    }
    const StateSpace again(cont.A(), cont.B(), cont.C(), cont.D(), dt);
    if (p.delay_s == 0 || p.delay_model == DelayModel::kNone) return again;
    const double samples = p.delay_s / dt;
    if (std::abs(samples - std::round(samples)) > 1e-9) {
      throw std::invalid_argument("plant.delay_s = " + format_value(p.delay_s) +
                                  ": a discrete plant takes a whole number of samples of " +
                                  format_value(dt) + " s");
    }
    return series(discrete_delay(static_cast<int>(std::llround(samples)), dt), again);
  }
  if (p.delay_s == 0 || p.delay_model == DelayModel::kNone) return c2d(cont, dt);
  if (p.delay_model == DelayModel::kExact) return c2d_with_input_delay(cont, dt, p.delay_s);
  return c2d(series(ss(pade(p.delay_s, p.pade_order)), cont), dt);
}

namespace detail {
namespace {

void read_plant_file(Loader& L, PlantConfig& p) {
  fs::path file = p.file;
  if (file.is_relative()) file = L.base() / file;
  std::error_code ec;
  const fs::path abs = fs::weakly_canonical(file, ec);
  p.file = (ec ? file : abs).string();
  std::string text;
  try {
    text = io::read_text_file(p.file);
  } catch (const std::invalid_argument& e) {
    L.add("plant.file", "\"" + p.file + "\"", std::string("cannot be read: ") + e.what());
    return;
  }
  Loader sub(p.file, L.base());
  json tree;
  if (!detail::parse_text(text, p.file, fs::path(p.file).extension() == ".json", tree, sub.pos,
                          L.problems)) {
    return;
  }
  sub.tree = json::object();
  sub.tree["plant"] = tree;
  // Offsets: the file's keys are written without the plant. prefix.
  Positions shifted;
  for (const auto& [k, v] : sub.pos) shifted["plant." + k] = v;
  sub.pos = shifted;
  static const std::set<std::string> allowed = {"A", "B", "C", "D", "num", "den", "dt_s"};
  for (const auto& [k, v] : tree.items()) {
    if (!allowed.count(k)) {
      sub.add("plant." + k, value_text(v),
              "unknown key in a plant file (allowed: A, B, C, D, num, den, dt_s)");
      sub.mark_bad("plant." + k);
    }
  }
  sub.check_keys(sub.tree, "");
  bool ok = false;
  if (sub.given("plant.A")) {
    p.a = sub.matrix("plant.A", ok);
    p.b = sub.matrix("plant.B", ok);
    p.c = sub.matrix("plant.C", ok);
    p.d = sub.given("plant.D") ? sub.matrix("plant.D", ok) : Matrix::Zero(1, 1);
    p.type = "file";
  } else if (sub.given("plant.num")) {
    const auto num = sub.list<double>("plant.num", {});
    const auto den = sub.list<double>("plant.den", {});
    p.num = Eigen::Map<const Vector>(num.data(), static_cast<Eigen::Index>(num.size()));
    p.den = Eigen::Map<const Vector>(den.data(), static_cast<Eigen::Index>(den.size()));
  } else {
    sub.add("", "", "a plant file must give A, B, C (and D) or num and den");
  }
  p.dt_s = sub.num("plant.dt_s", 0.0);
  L.problems.insert(L.problems.end(), sub.problems.begin(), sub.problems.end());
}

PlantConfig read_plant(Loader& L) {
  PlantConfig p;
  p.type = L.str("plant.type", "vcm");
  // Keys of another plant type are errors, not silently ignored.
  for (const KeySpec& spec : key_table()) {
    if (spec.applies_to.empty() || !starts_with(spec.key, "plant.")) continue;
    const std::string key(spec.key);
    if (!L.given(key) || L.is_bad(key)) continue;
    const bool applies =
        spec.applies_to == p.type || (key == "plant.dt_s" && (p.type == "ss" || p.type == "tf"));
    if (!applies) {
      L.add(key, L.shown(key),
            "applies only to plant.type = " + std::string(spec.applies_to) + " (plant.type is \"" +
                p.type + "\")");
      L.mark_bad(key);
    }
  }
  const VcmParameters def;
  p.vcm.gain = L.num("plant.k", def.gain);
  p.vcm.f1_hz = L.num("plant.f1_hz", def.f1_hz);
  p.vcm.f2_hz = L.num("plant.f2_hz", def.f2_hz);
  p.vcm.zeta1 = L.num("plant.zeta1", def.zeta1);
  p.vcm.zeta2 = L.num("plant.zeta2", def.zeta2);
  p.vcm.gamma1 = L.num("plant.gamma1", def.gamma1);
  p.vcm.gamma2 = L.num("plant.gamma2", def.gamma2);
  p.delay_convention = L.str("plant.delay_convention", "table1");
  p.ieej_case = static_cast<int>(L.integer("plant.case", 1));
  if (p.type == "ieej_v1" && L.given("plant.delay_s")) {
    // The benchmark fixes its plant, delay included (IEEJ.md: Td = 10 us exact).
    L.add("plant.delay_s", L.shown("plant.delay_s"),
          "the ieej_v1 plant has its own delay (10 us): remove plant.delay_s");
    L.mark_bad("plant.delay_s");
  }
  const double given_delay = L.num("plant.delay_s", p.type == "vcm"       ? def.delay_s
                                                    : p.type == "ieej_v1" ? ieej::kDelayS
                                                                          : 0.0);
  p.vcm.delay_s = given_delay;
  p.delay_s = given_delay;
  if (p.type != "vcm") p.delay_convention = "table1";
  if (p.type == "vcm" && p.delay_convention == "transport") {
    const double zoh = 0.5 / 11000.0;
    p.delay_s = given_delay - zoh;
    if (!(p.delay_s >= 0)) {
      L.add("plant.delay_s", format_value(given_delay),
            "must be >= " + format_value(zoh) +
                " s with delay_convention = \"transport\" (Table 1's 11 kHz ZOH half sample is "
                "subtracted from it)");
      p.delay_s = 0;
    }
  }
  // The benchmark's delay is exact (IEEJ.md); every other plant keeps the paper's Pade default.
  const std::string model = L.str("plant.delay_model", p.type == "ieej_v1" ? "exact" : "pade");
  p.delay_model = parse_delay_model(model);
  p.pade_order = static_cast<int>(L.integer("plant.pade_order", 3));
  p.substeps = static_cast<int>(L.integer("plant.substeps", 1));
  bool ok = false;
  if (p.type == "ss") {
    for (const char* m : {"plant.A", "plant.B", "plant.C"}) {
      if (!L.given(m)) L.add(m, "(missing)", "required with plant.type = \"ss\" (a matrix)");
    }
    p.a = L.matrix("plant.A", ok);
    p.b = L.matrix("plant.B", ok);
    p.c = L.matrix("plant.C", ok);
    p.d = L.given("plant.D") ? L.matrix("plant.D", ok) : Matrix::Zero(1, 1);
  } else if (p.type == "tf") {
    for (const char* m : {"plant.num", "plant.den"}) {
      if (!L.given(m)) L.add(m, "(missing)", "required with plant.type = \"tf\" (an array)");
    }
    const auto num = L.list<double>("plant.num", {});
    const auto den = L.list<double>("plant.den", {});
    p.num = Eigen::Map<const Vector>(num.data(), static_cast<Eigen::Index>(num.size()));
    p.den = Eigen::Map<const Vector>(den.data(), static_cast<Eigen::Index>(den.size()));
  } else if (p.type == "file") {
    if (!L.given("plant.file")) {
      L.add("plant.file", "(missing)", "required with plant.type = \"file\" (a path)");
    } else if (L.usable("plant.file")) {
      p.file = L.str("plant.file", "");
      read_plant_file(L, p);
    }
  }
  if (p.type != "file") p.dt_s = L.num("plant.dt_s", 0.0);
  return p;
}

}  // namespace

StateSpace controller_rate_plant(const Scenario& s) {
  Scenario at_fs = s;
  at_fs.plant.substeps = 1;
  if (at_fs.plant.dt_s > 0) at_fs.plant.dt_s = 1.0 / s.sample_rate_hz;  // ZOH is exact at fs
  return discrete_plant(at_fs);
}

namespace {

constexpr int kMaxPlantStates = 16;  // the simulator's sim::LtiPlant<16>

}  // namespace

// The discretised plant's state count from the configuration alone: an exact delay of 0.5 s
// at 100 kHz would be a 50 000-state system (20 GB of matrices) before the state limit was
// checked on it.
bool check_plant_size(Loader& L, const Scenario& s) {
  const PlantConfig& p = s.plant;
  const double fs = s.sample_rate_hz * p.substeps;
  std::string order_key = "plant";
  double order = 6;  // the VCM of Eq. (22): 1/s^2 and two second-order modes
  if (p.type == "ieej_v1") {
    order = 2 * ieej::kModes;  // seven modes, each a [position; velocity] pair
  } else if (p.type != "vcm") {
    order_key = p.a.size() > 0 ? "plant.A" : "plant.den";
    order = p.a.size() > 0 ? static_cast<double>(p.a.rows())
                           : std::max(0.0, static_cast<double>(p.den.size()) - 1);
  }
  if (order > kMaxPlantStates) {
    L.add(order_key, format_value(order) + " states",
          "the plant must have at most " + std::to_string(kMaxPlantStates) +
              " states (delay included) for the simulator");
    return false;
  }
  if (p.delay_s == 0 || p.delay_model == DelayModel::kNone) return true;
  const bool discrete = p.type != "vcm" && p.type != "ieej_v1" && p.dt_s > 0;
  const double samples = p.delay_s * fs;
  const double delay_states = discrete                              ? std::round(samples)
                              : p.delay_model == DelayModel::kExact ? std::ceil(samples - 1e-9)
                                                                    : p.pade_order;
  if (order + delay_states > kMaxPlantStates) {
    const std::string how = discrete ? "a discrete plant delays by whole samples, one state each"
                                     : "delay_model = \"exact\" stores floor(T_d/dt) + 1 input "
                                       "samples, one state each";
    L.add("plant.delay_s",
          L.given("plant.delay_s") ? L.shown("plant.delay_s") : format_value(p.delay_s),
          "at " + format_value(fs) + " Hz the delay takes " + format_value(delay_states) +
              " states (" + how + ") on top of the plant's " + format_value(order) +
              "; the simulator's plant takes at most " + std::to_string(kMaxPlantStates) +
              ": use delay_model = \"pade\" (pade_order states), a shorter delay or a lower "
              "sample rate");
    return false;
  }
  return true;
}

void build_plant(Loader& L, Scenario& s) {
  s.actuator_saturation_a = L.num("actuator.saturation_a", 0.0);
  s.plant = read_plant(L);
}

bool check_discrete_plant(Loader& L, const StateSpace& pd) {
  if (pd.nstates() > kMaxPlantStates) {
    L.add("plant", std::to_string(pd.nstates()) + " states",
          "the discretised plant (delay included) must have at most 16 states for the "
          "simulator");
    return false;
  }
  if (pd.D().cwiseAbs().maxCoeff() != 0) {
    L.add("plant.D", format_value(pd.D()(0, 0)),
          "must be 0: the simulator measures q[k] before u[k] is applied (strictly proper "
          "plant; DESIGN.md section 4)");
    return false;
  }
  return true;
}

}  // namespace detail
}  // namespace smlc::scenario
