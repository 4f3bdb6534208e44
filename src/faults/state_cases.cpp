// Restored learned state on a changed period or plant (issue 7): refused with a clear error if
// incompatible, carried over if only the period changed, never silently misapplied.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rig.hpp"
#include "smlc/faults/faults.hpp"
#include "smlc/io/learned_state.hpp"

namespace smlc::faults {
namespace {

using namespace detail;

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_all(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

bool all_zero(const Smlc& c) {
  for (double v : c.coefficients()) {
    if (v != 0.0) return false;
  }
  return true;
}

// A refusal case: the message must name `field`, and the controller stay untouched.
struct Refusal {
  std::string what;
  std::string field;
  bool refused = false, named = false, untouched = false;
  std::string message;
};

}  // namespace

std::vector<FaultRow> restored_state(const std::string& scratch_dir) {
  namespace fs = std::filesystem;
  const fs::path dir(scratch_dir);
  fs::create_directories(dir);
  const fs::path file = dir / "learned_state.txt";
  // A converged SMLC saved at the start of period 30 (phase 0 of both the controller and the
  // disturbance, so that a fresh run restored from it starts in phase).
  Bench trained(vcm_plant(), d1(), pd_config(), smlc_config());
  trained.run_to_period(30);
  io::save_learned_state(file, trained.smlc.controller, plant_description());
  std::vector<FaultRow> rows;

  // 1. Same configuration: restored as is; the continuation is bit-identical.
  {
    FaultRow row;
    row.id = "restore_same";
    row.title = "Restored learned state, same controller";
    row.command = "smlc faults --only " + row.id;
    Smlc restored;
    (void)restored.init(smlc_config(), kDt);
    const std::string note = io::restore_learned_state(file, restored, plant_description());
    Smlc original = trained.smlc.controller;  // continues from the same state
    bool same = note.empty();
    // Feed both the same error sequence (one period of the recorded error would do; a
    // deterministic sequence is enough to compare their outputs bit for bit).
    for (int i = 0; i < 5000 && same; ++i) {
      const double e = 0.1 * std::sin(0.01 * i) + 1e-3 * (i % 7);
      const auto a = original.step(e);
      const auto b = restored.step(e);
      same = a.u == b.u && a.w == b.w;
    }
    row.pass = same;
    row.injected =
        "learned state saved after 30 periods, restored into a fresh controller with "
        "the same N, T, dt, gains and plant";
    row.pd = "-";
    row.smlc = same ? "restored without a note; outputs identical bit for bit to the original "
                      "over 5000 samples"
                    : "restored outputs differ from the original";
    row.criterion = "no note; outputs bit-identical to the uninterrupted controller";
    row.measured = std::string("bit-identical: ") + (same ? "yes" : "no");
    row.values["bit_identical"] = same;
    rows.push_back(std::move(row));
  }

  // 2. Changed period (the spindle runs at 61 Hz now): carried over, learning still useful.
  {
    FaultRow row;
    row.id = "restore_period";
    row.title = "Restored learned state, changed period";
    row.command = "smlc faults --only " + row.id;
    constexpr double kF = 61.0;
    Bench warm(vcm_plant(), d1(kF), pd_config(), smlc_config(kN, 1.0 / kF));
    const std::string note =
        io::restore_learned_state(file, warm.smlc.controller, plant_description());
    Bench cold(vcm_plant(), d1(kF), pd_config(), smlc_config(kN, 1.0 / kF));
    warm.run_to_period(3);
    cold.run_to_period(3);
    const double warm_rms = warm.smlc_stats.rms_um[0], cold_rms = cold.smlc_stats.rms_um[0];
    const double pd_rms = warm.pd_stats.rms_um[0];
    // The carried-over coefficients describe the same waveform on the normalised axis: the
    // first period after the restore must start far better than a cold start (< 25 % of its
    // RMS: the 1.6 % time scaling of the waveform and the start transient of the plant from
    // rest remain).
    const bool noted = note.find("period changed") != std::string::npos;
    row.pass = noted && warm_rms < 0.25 * cold_rms;
    row.injected =
        "state learned at T = 1/60 s restored into a controller with T = 1/61 s, run "
        "against the disturbance at 61 Hz";
    row.pd = "first period RMS " + fmt(pd_rms) + " um";
    row.smlc = "accepted with the note \"" + note + "\"; first period RMS " + fmt(warm_rms) +
               " um (cold start " + fmt(cold_rms) + " um)";
    row.criterion =
        "accepted with a note naming the period change; first-period RMS < 25 % of "
        "a cold start's";
    row.measured = "warm/cold first-period RMS ratio " + fmt(warm_rms / cold_rms);
    row.values = {{"warm_rms_um", warm_rms}, {"cold_rms_um", cold_rms}, {"noted", noted ? 1. : 0.}};
    rows.push_back(std::move(row));
  }

  // 3. Incompatible: each refused with the field named, the controller untouched.
  {
    FaultRow row;
    row.id = "restore_incompatible";
    row.title = "Restored learned state, changed plant / N / gains / dt / corrupted";
    row.command = "smlc faults --only " + row.id;
    std::vector<Refusal> cases;
    auto attempt = [&](const std::string& what, const std::string& field, const fs::path& path,
                       const SmlcConfig& cfg, double dt, const std::string& plant) {
      Refusal r;
      r.what = what;
      r.field = field;
      Smlc c;
      (void)c.init(cfg, dt);
      try {
        (void)io::restore_learned_state(path, c, plant);
      } catch (const io::LearnedStateError& e) {
        r.refused = true;
        r.message = e.what();
        r.named = r.message.find(field) != std::string::npos;
      }
      r.untouched = all_zero(c) && c.clock().raw().residue == 0 && c.clock().raw().acc == 0;
      cases.push_back(r);
    };
    attempt("plant resonances +15 %", "plant", file, smlc_config(), kDt, plant_description(1.15));
    attempt("plant gain -10 %", "plant", file, smlc_config(), kDt, plant_description(1.0, 0.9));
    attempt("N = 34", "N: file 25, controller 34", file, smlc_config(34), kDt, plant_description());
    SmlcConfig k_changed = smlc_config();
    k_changed.K *= 1.1;
    attempt("K x 1.1", "K: file", file, k_changed, kDt, plant_description());
    SmlcConfig kl_changed = smlc_config();
    kl_changed.KL *= 2;
    attempt("KL x 2", "KL: file", file, kl_changed, kDt, plant_description());
    attempt("dt = 20 us (50 kHz)", "sample_time_s", file, smlc_config(), 2 * kDt,
            plant_description());
    const std::string good = read_all(file);
    std::string flipped = good;
    flipped[flipped.size() / 2] ^= 0x01;  // one bit in a coefficient line
    write_all(dir / "flipped.txt", flipped);
    attempt("one bit flipped", "checksum", dir / "flipped.txt", smlc_config(), kDt,
            plant_description());
    write_all(dir / "truncated.txt", good.substr(0, good.size() / 2));
    attempt("truncated to half", "learned state", dir / "truncated.txt", smlc_config(), kDt,
            plant_description());
    attempt("missing file", "learned state", dir / "no_such_file.txt", smlc_config(), kDt,
            plant_description());
    int ok = 0;
    std::string detail;
    for (const Refusal& r : cases) {
      const bool good_case = r.refused && r.named && r.untouched;
      ok += good_case;
      // The last line of the message: the difference named (or the parse error).
      std::string last = r.message.substr(
          r.message.rfind('\n') == std::string::npos ? 0 : r.message.rfind('\n') + 1);
      last.erase(0, last.find_first_not_of(' '));
      detail += (detail.empty() ? "" : "; ") + r.what + ": " +
                (good_case ? "refused" : "NOT refused properly") + " (\"" + last + "\")";
    }
    row.pass = ok == static_cast<int>(cases.size());
    row.values["refused_properly"] = ok;
    row.values["cases"] = static_cast<double>(cases.size());
    row.injected =
        "the saved state restored into controllers with another plant description "
        "(resonances +15 %, gain -10 %), N, K, K_L, dt; a file with one bit flipped; "
        "a truncated file; a missing file";
    row.pd = "-";
    row.smlc = std::to_string(ok) + " of " + std::to_string(cases.size()) +
               " refused with the difference named, controller untouched";
    row.criterion =
        "every case refused (LearnedStateError), the message names the field, the "
        "controller's coefficients and phase unchanged (all zero)";
    row.measured = detail;
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace smlc::faults
