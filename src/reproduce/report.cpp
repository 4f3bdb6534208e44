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
  o << "| controller | K A/(um/s) | Lambda 1/s | KL A/um | N | lead | KL h/K | predicted factor "
       "/ period | phase limit Hz | status | steady RMS um | periods to 1 % of PD | "
    << g4(f0) << " Hz component um | u RMS A |\n";
  o << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < r.output.controllers.size(); ++i) {
    const auto& c = r.output.controllers[i];
    const auto& cfg = s.controllers[i];
    const auto& m = c.metrics;
    const auto h = m.harmonics_um.find(f0);
    o << "| " << c.name << " | " << g4(c.learning ? cfg.smlc.K : cfg.pid.K) << " | "
      << g4(c.learning ? cfg.smlc.Lambda : cfg.pid.Lambda) << " | ";
    if (c.learning) {
      o << g4(cfg.smlc.KL) << " | " << cfg.smlc.N << " | " << cfg.smlc.lead_samples << " | ";
      if (c.convergence) {
        o << g4(c.convergence->natural_gain) << " | " << g4(c.convergence->exact.factor_per_period)
          << " | " << g4(c.convergence->frequency.phase_limit_hz) << " | ";
      } else {
        o << "n/a | n/a | n/a | ";
      }
    } else {
      o << "- | - | - | - | - | - | ";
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
  return "PD loop at " + g4(r.output.scenario.sample_rate_hz) +
         " Hz: " + analysis::describe_margins(m) + " (minimum over all " +
         std::to_string(m.crossings_hz.size()) + " 0 dB crossings); phase margin " +
         g4(r.pd_first_crossing_phase_margin_deg) + " deg at the first crossing.";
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
    o << "period,repetitive_noise_over_pd,repetitive_no_noise_over_pd\n";
    for (std::size_t i = 0; i < std::min(a.repetitive_noise.size(), a.repetitive_clean.size());
         ++i) {
      o << i + 1 << "," << io::shortest(a.repetitive_noise[i]) << ","
        << io::shortest(a.repetitive_clean[i]) << "\n";
    }
    out.emplace_back("fig7/repetitive.csv", o.str());
  }
  if (s->id == "fig8") {
    const FrequencyAssessment a = assess_frequency(*s);
    std::ostringstream o;
    o << "f0_hz,paper_N,paper_factor,paper_periods_to_10pct,paper_last_ratio,working_N,"
         "working_lead,working_factor,working_periods_to_10pct,working_last_ratio\n";
    const auto p = [](const std::optional<int>& v) { return v ? std::to_string(*v) : ""; };
    for (const auto& r : a.rows) {
      o << io::shortest(r.f0_hz) << "," << r.paper.N << "," << io::shortest(r.paper.factor) << ","
        << p(r.paper.periods_to_10pct) << "," << io::shortest(r.paper.last_ratio) << ","
        << r.working.N << "," << r.working.lead_samples << "," << io::shortest(r.working.factor)
        << "," << p(r.working.periods_to_10pct) << "," << io::shortest(r.working.last_ratio)
        << "\n";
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
  o << "## Claims\n\n| claim | scenario | measured | verdict | why |\n|---|---|---|---|---|\n";
  for (const Claim& c : claims) {
    o << "| " << c.claim << " | " << c.scenario << " | " << c.measured << " | **"
      << to_string(c.verdict) << "** | " << c.why << " |\n";
  }
  o << "\nVerdicts: *holds* = with the paper's own setting; *holds_with_other_setting* = the "
       "paper's setting fails on this plant, a stated other setting shows the behaviour; "
       "*does_not_hold* = not observed on this plant.\n";
  o << "\nThe paper gives no gains: K and Lambda are chosen from the PD loop's margins (printed "
       "in each section; the reasons are in the scenario files); the learning gains are stated as "
       "KL and as the natural scale KL h/K "
       "(unit-area kernel: fastest near 3, divergent above about 5). Predicted factors are the "
       "asymptotic error ratio per period of the Q = 0, unquantised linearisation "
       "(DESIGN.md section 3).\n";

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
          "Input noise and measurement noise as stated in the claim. With Q = 0 the loop is "
          "linear, so the repetitive part of the error with noise is the run with noise minus "
          "the run with the same noise alone (same seed); it is compared with the run without "
          "noise.",
          {"error.png", "repetitive.png", "period_rms.png"});
  section("fig8", "Fig. 8: convergence against disturbance frequency at 1 kHz",
          "Per-period RMS relative to PD's for each fundamental: one fixed KL (smlc_paper) and "
          "a setting per frequency (smlc).",
          {"convergence.png", "periods_vs_frequency.png"});
  section("fig12", "Fig. 12: emulated experiment, 1 Hz",
          "1 kHz, 0.1 um encoder, N = 100, fixed KL; two assumed I/O delays.", {"error.png"});
  section("fig13", "Fig. 13: emulated experiment at 1, 5 and 10 Hz",
          "The same fixed KL and N = 100 at 1, 5 and 10 Hz, for both I/O delays.",
          {"error.png", "period_rms.png"});
  section("sec4", "Section 4: 200 Hz, N = 100, at 20 kHz and 10 kHz",
          "d = 2T/N = 0.1 ms; d >= 2 dt needs dt <= 0.05 ms (20 kHz).", {"period_rms.png"});
  return o.str();
}

}  // namespace smlc::reproduce
