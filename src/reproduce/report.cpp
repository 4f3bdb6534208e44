// DIR/report.md and the tables the plots read; every number comes from the results.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "smlc/analysis/loop_response.hpp"
#include "smlc/io/results.hpp"
#include "smlc/reproduce/claims.hpp"
#include "smlc/version.hpp"

namespace smlc::reproduce {
namespace {

std::string g4(double v) {
  if (std::isnan(v)) return "n/a";
  if (!std::isfinite(v)) return v > 0 ? "inf" : "-inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
std::string opt_int(const std::optional<int>& v) { return v ? std::to_string(*v) : "never"; }

const ScenarioResult* get(const std::vector<ScenarioResult>& rs, const std::string& id) {
  for (const auto& r : rs) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

// The controllers of one run as a Markdown table.
std::string controller_table(const RunResult& r) {
  std::ostringstream o;
  const scenario::Scenario& s = r.output.scenario;
  const double f0 = s.disturbance.f0_hz;
  o << "| controller | K A/(um/s) | Lambda 1/s | Q A | phi um/s | KL A/um | N | lead | KL h/K | "
       "predicted factor (Q = 0) / period | phase limit Hz | status | steady RMS um | periods "
       "to 1 % of PD | "
    << g4(f0) << " Hz component um | u RMS A |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.output.controllers.size(); ++i) {
    const auto& c = r.output.controllers[i];
    const auto& cfg = s.controllers[i];
    const auto& m = c.metrics;
    const auto h = m.harmonics_um.find(f0);
    o << "| " << c.name << " | " << g4(c.learning ? cfg.smlc.K : cfg.pid.K) << " | "
      << g4(c.learning ? cfg.smlc.Lambda : cfg.pid.Lambda) << " | ";
    if (c.learning) {
      o << g4(cfg.smlc.Q) << " | " << g4(cfg.smlc.boundary_layer) << " | " << g4(cfg.smlc.KL)
        << " | " << cfg.smlc.N << " | " << cfg.smlc.lead_samples << " | ";
      if (c.convergence) {
        o << g4(c.convergence->natural_gain) << " | " << g4(c.convergence->exact.factor_per_period)
          << " | " << g4(c.convergence->frequency.phase_limit_hz) << " | ";
      } else {
        o << "n/a | n/a | n/a | ";
      }
    } else {
      o << "- | - | - | - | - | - | - | - | ";
    }
    o << sim::to_string(c.status) << " | " << (m.steady_rms_um ? g4(*m.steady_rms_um) : "n/a")
      << " | " << (c.learning ? opt_int(m.periods_to_1pct) : "-") << " | "
      << (h != m.harmonics_um.end() ? g4(h->second) : "n/a") << " | "
      << (m.u_rms_a ? g4(*m.u_rms_a) : "n/a") << " |\n";
  }
  return o.str();
}

std::string margins_line(const RunResult& r) {
  if (!r.pd_margins) return "";
  const StabilityMargins& m = *r.pd_margins;
  std::string crossings;
  for (const auto& x : r.pd_crossing_margins) {
    crossings += (crossings.empty() ? "" : ", ") + g4(x.frequency_hz) + " Hz (phase " +
                 g4(x.phase_deg) + " deg, margin " + g4(x.margin_deg) + " deg)";
  }
  return "PD loop at " + g4(r.output.scenario.sample_rate_hz) + " Hz (sensor delay " +
         std::to_string(r.output.scenario.sensor.delay_samples) +
         " samples, counted once): phase margin " + g4(r.pd_phase_margin_deg) + " deg at " +
         g4(r.pd_phase_margin_hz) +
         " Hz (the smallest distance of the phase to -180 deg + 360 k "
         "over the " +
         std::to_string(r.pd_crossing_margins.size()) + " 0 dB crossings: " + crossings +
         "); gain margin " + g4(m.gain_margin_db) + " dB at " + g4(m.gm_freq_hz) +
         " Hz; peak sensitivity " + g4(m.peak_sensitivity) + " at " + g4(m.peak_sensitivity_hz) +
         " Hz.";
}

std::string section_runs(const ScenarioResult& s) {
  std::ostringstream o;
  for (const RunResult& r : s.runs) {
    if (s.has_runs) {
      o << "\n**Run `" << r.name << "`** (overrides:";
      if (r.overrides.empty()) o << " none";
      for (const auto& x : r.overrides) o << " `" << x << "`";
      o << ")\n\n";
    } else {
      o << "\n";
    }
    o << margins_line(r) << "\n\n" << controller_table(r);
    if (r.refused_without_allow) {
      o << "\nWithout `allow_undersampled_basis = true` validation refuses this run:\n\n```\n"
        << *r.refused_without_allow << "```\n";
    }
  }
  if (!s.warnings.empty()) {
    o << "\nWarnings printed for this scenario:\n\n";
    for (const auto& w : s.warnings) o << "- " << w << "\n";
  }
  return o.str();
}

void image(std::ostringstream& o, const std::string& path, const std::string& alt) {
  o << "\n![" << alt << "](" << path << ")\n";
}

}  // namespace

std::vector<std::pair<std::string, std::string>> plot_tables(
    const std::vector<ScenarioResult>& results) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const ScenarioResult& r : results) {
    for (auto& t : plot_tables(r)) out.push_back(std::move(t));
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> plot_tables(const ScenarioResult& result) {
  std::vector<std::pair<std::string, std::string>> out;
  const ScenarioResult* s = &result;
  if (s->id == "fig7") {
    const NoiseAssessment a = assess_noise(*s);
    std::ostringstream o;
    o << "period,repetitive_noise_over_pd,repetitive_no_noise_over_pd,"
         "repetitive_noise_q0_over_pd,repetitive_no_noise_q0_over_pd\n";
    const auto at = [](const std::vector<double>& v, std::size_t i) {
      return i < v.size() ? io::shortest(v[i]) : std::string();
    };
    for (std::size_t i = 0; i < std::min(a.repetitive_noise.size(), a.repetitive_clean.size());
         ++i) {
      o << i + 1 << "," << io::shortest(a.repetitive_noise[i]) << ","
        << io::shortest(a.repetitive_clean[i]) << "," << at(a.repetitive_noise_q0, i) << ","
        << at(a.repetitive_clean_q0, i) << "\n";
    }
    out.emplace_back("fig7/repetitive.csv", o.str());
  }
  if (s->id == "fig8") {
    const FrequencyAssessment a = assess_frequency(*s);
    std::ostringstream o;
    o << "f0_hz,paper_N,paper_factor,paper_periods_to_10pct,paper_last_ratio,paper_floor_ratio,"
         "paper_floor_period,working_N,working_lead,working_factor,working_periods_to_10pct,"
         "working_last_ratio,working_floor_ratio,working_floor_period\n";
    const auto p = [](const std::optional<int>& v) { return v ? std::to_string(*v) : ""; };
    for (const auto& r : a.rows) {
      o << io::shortest(r.f0_hz) << "," << r.paper.N << "," << io::shortest(r.paper.factor) << ","
        << p(r.paper.periods_to_10pct) << "," << io::shortest(r.paper.last_ratio) << ","
        << io::shortest(r.paper.min_ratio) << "," << r.paper.min_period << "," << r.working.N << ","
        << r.working.lead_samples << "," << io::shortest(r.working.factor) << ","
        << p(r.working.periods_to_10pct) << "," << io::shortest(r.working.last_ratio) << ","
        << io::shortest(r.working.min_ratio) << "," << r.working.min_period << "\n";
    }
    out.emplace_back("fig8/convergence.csv", o.str());
  }
  return out;
}

std::string report_markdown(const std::vector<ScenarioResult>& results,
                            const std::vector<Claim>& claims) {
  std::ostringstream o;
  o << "# smlc reproduce: the paper, claim by claim\n\n"
    << "smlc " << version()
    << ". Every number below is computed by this run (`smlc reproduce`); the verdicts come from "
       "the same functions as the `paper` tests (src/reproduce/claims.cpp). How to read it: "
       "docs/reproduction.md.\n\n";
  o << "## Claims\n\n| claim | scenario | criterion | measured | verdict | why |\n"
       "|---|---|---|---|---|---|\n";
  for (const Claim& c : claims) {
    o << "| " << c.claim << " | " << c.scenario << " | " << c.criterion << " | " << c.measured
      << " | **" << to_string(c.verdict) << "** | " << c.why << " |\n";
  }
  o << "\nVerdicts: *holds* = the criterion is met with the paper's law and the settings it "
       "gives (ours where it gives none, stated); *holds_with_other_setting* = met only with a "
       "stated setting outside the paper's (Q = 0, a boundary layer, a phase lead, a tuned "
       "gain); *does_not_hold* = not met on this plant; *not_tested* = smlc cannot run it yet. "
       "Rows marked \"extra (ours)\" are findings beside the paper's claims, each with its own "
       "criterion. The criteria are stated in docs/reproduction.md before any number.\n";
  o << "\nThe paper gives no gains: K and Lambda are chosen from the PD loop's margins (printed "
       "in each section; the reasons are in the scenario files); the learning gains are stated as "
       "KL and as the natural scale KL h/K "
       "(unit-area kernel: fastest near 3, divergent above about 5). Every smlc* controller "
       "without _q0 runs the paper's full law u = w~ - K s - Q sgn(s) with Q = 1.32 mA = 0.1 "
       "max |d1| (the reaching condition once the learned feedforward is within a tenth of the "
       "disturbance bound; sec4 and smlc_lead run Q = 0); the *_q0 rows are the same with "
       "Q = 0, the linear reference. Predicted factors are the asymptotic error ratio per "
       "period of the Q = 0, unquantised linearisation (DESIGN.md section 3).\n";

  const auto section = [&](const std::string& id, const std::string& title, const std::string& text,
                           std::vector<std::string> images) {
    const ScenarioResult* s = get(results, id);
    if (!s) return;
    o << "\n## " << title << " (`scenarios/" << id << ".toml`)\n\n" << text << "\n";
    for (const auto& im : images) image(o, id + "/" + im, title);
    if (id != "fig2to4") o << section_runs(*s);
  };
  section("fig2to4", "Figs. 2-4: the learning basis",
          "Drawn from the kernel's own regressor() (the z_i(t) the controller uses): the "
          "periodic hat functions Phi_i with support d = 2h (Eq. 14), an influence function "
          "(the shape of Eq. 23) approximated by N = 5 hats, and the triangular kernel of span "
          "sp = 1.5 h at t1 = sp/4 (wrapping over 0), t2 = T/2 and t3 = T - sp/4 (wrapping over "
          "T), with the resulting z_i(t).",
          {"shape_functions.png", "approximation.png", "kernels.png"});
  section("fig5", "Fig. 5: PD vs SMLC at 100 kHz",
          "Error over time (PD dotted, SMLC solid) and per-period RMS. PD and every SMLC use "
          "the same K and Lambda (the paper's impartial comparison).",
          {"error.png", "period_rms.png"});
  section("fig6", "Fig. 6: spectra after convergence",
          "Welch PSD (Hann, 50 % overlap) of the error over the last half of the run; 60 Hz "
          "(the paper's claim) and the other disturbance harmonics (ours) marked.",
          {"spectrum.png"});
  section("fig7", "Fig. 7: with white noise",
          "Input noise and measurement noise as stated in the claim; the claims compare the "
          "full-law SMLC with the PD under the same noise (total, RPE, NRPE 3 sigma), and the "
          "error the disturbance adds with the noise present (run with noise minus the run with "
          "the same noise alone, every sample) with the run without noise. With Q = 0 (smlc_q0) "
          "the loop is linear and that difference is exactly the repeatable part.",
          {"error.png", "repetitive.png", "period_rms.png"});
  section("fig8", "Fig. 8: convergence against disturbance frequency at 1 kHz",
          "Per-period RMS relative to PD's for each fundamental: one fixed KL (smlc_paper) and "
          "a setting per frequency (smlc), both the full law; the floor each run reaches and "
          "whether it grows after it are in the claim rows.",
          {"convergence.png", "periods_vs_frequency.png"});
  section("fig12", "Fig. 12: emulated experiment, 1 Hz",
          "1 kHz, 0.1 um encoder, N = 100, fixed KL; two assumed I/O delays.", {"error.png"});
  section("fig13", "Fig. 13: emulated experiment at 1, 5 and 10 Hz",
          "The same fixed KL and N = 100 at 1, 5 and 10 Hz, for both I/O delays.",
          {"error.png", "period_rms.png"});
  section("sec4", "Section 4: 200 Hz, N = 100, at 20, 11 and 10 kHz",
          "d = 2T/N = 0.1 ms; d >= 2 dt needs dt <= 0.05 ms (20 kHz). A grid of N = 100 "
          "settings (sp, KL) at each rate, the remedy N = 10 with a 0.3 ms lead, and Table 1's "
          "own 11 kHz with the model's own ZOH half sample.",
          {"period_rms.png"});
  return o.str();
}

}  // namespace smlc::reproduce
