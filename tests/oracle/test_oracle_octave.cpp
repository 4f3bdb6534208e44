// Our LTI toolkit against Octave's control package (Debian's octave + octave-control),
// computed at test time by tests/oracle/octave_oracle.m from the same state-space matrices:
// freqresp of continuous systems, c2d (zoh, tustin, prewarp, matched) compared by frequency
// response, lsim step and unit-pulse responses (Markov parameters), margin. Octave is started
// once for the whole file. Fails (does not skip) when octave-cli or the control package is
// missing. (Octave's control package has no pade and no delays: those are SciPy's.)
#include "oracle/oracle_common.hpp"

using namespace oracle;

namespace {

struct Loop {
  std::string name;
  StateSpace sys;
  double tol = 1.4901161193847656e-08;  ///< margin's root filter |abs(z) - 1| < tol (sqrt(eps))
};

StateSpace pd(double crossover_hz, double t) {
  // u = -K (e' + Lambda e), backward difference; K = 2 pi fc / k, Lambda = 2 pi fc / 3 (k/s^2).
  const double k = 1.3e8;
  const double kk = 2 * M_PI * crossover_hz / k;
  const double lam = 2 * M_PI * crossover_hz / 3;
  return tf_ss({kk * (1 / t + lam), -kk / t}, {1, 0}, t);
}

std::vector<Loop> loops() {
  std::vector<Loop> l;
  l.push_back({"third_order_K2", tf_ss({2}, {1, 3, 2, 0})});
  l.push_back({"octave_doc_24", tf_ss({24}, {1, 6, 11, 6})});
  l.push_back({"octave_doc_24_zoh_0.3", smlc::c2d(tf_ss({24}, {1, 6, 11, 6}), 0.3)});
  // Discrete loops with the plant's double pole at z = 1: Octave's margin keeps roots of its
  // |L|^2 - 1 polynomial with |abs(z) - 1| < tol. That polynomial's roots next to the cluster
  // at z = 1 are computed only to ~1e-3 in modulus, so with the default sqrt(eps) (and up to
  // 1e-4, tried) Octave discards the crossing and reports none (PM 180, frequency NaN).
  // tol = 1e-2 keeps it; the phase crossings are found either way.
  l.push_back(
      {"pd_rigid_1k", smlc::series(pd(50, 1e-3), smlc::c2d(smlc::vcm_rigid_body(), 1e-3)), 1e-2});
  l.push_back({"pd_vcm_pade3_1k", smlc::series(pd(50, 1e-3), smlc::vcm_discrete(1e3)), 1e-2});
  // Not compared: the 100 kHz PD loop on the VCM (11th-order discrete transfer function,
  // five 0 dB crossings). Octave's polynomial route finds no gain crossing there even with
  // tol = 1e-2 and a gain margin of 7.25 at a spurious root; ours is checked in
  // tests/unit/test_vcm.cpp (|L| = 1 at each refined crossing, PM = min over them).
  return l;
}

struct OctaveData {
  std::vector<Case> cases;
  std::vector<Loop> loops;
  json answer;
  std::string error;
};

std::string key_of(size_t i) { return "s" + std::to_string(i); }

OctaveData& data() {
  static OctaveData d = [] {
    OctaveData r;
    r.cases = cases(/*include_pade_delay=*/false);
    r.loops = loops();
    json req;
    req["systems"] = json::array();
    for (size_t i = 0; i < r.cases.size(); ++i) {
      json j = case_json(r.cases[i], {"zoh", "tustin"});
      j["key"] = key_of(i);
      req["systems"].push_back(j);
    }
    req["margins"] = json::array();
    for (const Loop& l : r.loops) {
      req["margins"].push_back({{"name", l.name},
                                {"A", mat_json(l.sys.A())},
                                {"B", mat_json(l.sys.B())},
                                {"C", mat_json(l.sys.C())},
                                {"D", mat_json(l.sys.D())},
                                {"dt", l.sys.dt()},
                                {"tol", l.tol}});
    }
    const auto dir = exchange_dir("octave");
    const auto in = dir / "request.json";
    const auto out = dir / "answer.json";
    std::ofstream(in) << req.dump();
    const std::string script = std::string(SMLC_SOURCE_DIR) + "/tests/oracle/octave_oracle.m";
    const auto [rc, log] =
        run("octave-cli --no-gui -q " + script + " " + in.string() + " " + out.string());
    if (rc != 0 || !std::filesystem::exists(out)) {
      r.error = "octave oracle failed (exit " + std::to_string(rc) +
                "; install octave and octave-control with scripts/setup.sh): " + log;
    } else {
      r.answer = read_json(out);
    }
    std::filesystem::remove_all(dir);
    return r;
  }();
  return d;
}

const json& answer_for(size_t i) { return data().answer.at("systems").at(key_of(i)); }

/// Frequency responses: 1e-9 relative (issue 2). Octave's freqresp of a state space prescales
/// (SLICOT TB01ID balancing) and solves (xI - A) \ B like ours; c2d zoh uses SLICOT MB05ND
/// (Pade expm) where we use Eigen's expm on a balanced matrix: both backward stable, with
/// (xI - A) condition numbers below ~1e5 on our grids.
constexpr double kFrTol = 1e-9;
/// Time responses relative to their peak: the same recursion on matrices agreeing to ~1e-14.
constexpr double kTimeTol = 1e-9;

}  // namespace

class Octave : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(data().error.empty()) << data().error; }
};

TEST_F(Octave, ContinuousFrequencyResponse) {
  for (size_t i = 0; i < data().cases.size(); ++i) {
    const Case& c = data().cases[i];
    if (c.sys.is_discrete()) continue;
    const double rel =
        max_rel_pointwise(our_freqresp(c.sys, c.freqs_hz), complex_of(answer_for(i), "fr_c"));
    report("octave", "freqresp", c.name, rel);
    EXPECT_LE(rel, kFrTol) << c.name;
  }
}

TEST_F(Octave, C2dByFrequencyResponse) {
  for (size_t i = 0; i < data().cases.size(); ++i) {
    const Case& c = data().cases[i];
    if (c.sys.is_discrete()) continue;
    const json& a = answer_for(i);
    struct M {
      const char* key;
      smlc::C2dMethod method;
      double prewarp;
    };
    std::vector<M> ms = {{"fr_zoh", smlc::C2dMethod::kZoh, 0},
                         {"fr_tustin", smlc::C2dMethod::kTustin, 0}};
    if (c.prewarp_hz > 0) ms.push_back({"fr_prewarp", smlc::C2dMethod::kTustin, c.prewarp_hz});
    if (a.contains("fr_matched_re")) ms.push_back({"fr_matched", smlc::C2dMethod::kMatched, 0});
    for (const M& m : ms) {
      const StateSpace d = smlc::c2d(c.sys, c.sample_time_s, m.method, m.prewarp);
      std::vector<std::complex<double>> ours = our_freqresp(d, c.freqs_d_hz);
      std::vector<std::complex<double>> theirs = complex_of(a, m.key);
      if (m.method == smlc::C2dMethod::kTustin) {
        // As in the SciPy oracle: Tustin puts an r-fold zero at z = -1, so relative accuracy
        // near Nyquist degrades as eps/|1+z|^r for any evaluation: compare up to 0.9 Nyquist.
        size_t nf = 0;
        while (nf < c.freqs_d_hz.size() && c.freqs_d_hz[nf] <= 0.9 * 0.5 / c.sample_time_s) ++nf;
        const size_t keep = nf * static_cast<size_t>(c.sys.ninputs() * c.sys.noutputs());
        ours.resize(keep);
        theirs.resize(keep);
      }
      const double rel = max_rel_pointwise(ours, theirs);
      report("octave", std::string("c2d_") + (m.key + 3), c.name, rel);
      // Matched goes through zeros and poles (Octave: of its ss -> tf conversion, ours: QZ on
      // the Rosenbrock pencil): a root of multiplicity one moves by ~eps times its condition
      // number, 1e-9 still holds for these low-order systems.
      // ZOH of the VCM at 100 kHz: Octave's SLICOT MB05ND takes the Pade expm of the
      // unbalanced [[A B],[0 0]] T (entries from 1e-5 to omega^2 T = 1.5e4), 5.6e-9 from us,
      // while SciPy's expm on the same matrices agrees with us to 1.5e-11
      // (test_oracle_scipy): the difference is Octave's; tolerance 2e-8 for that case only.
      const bool mb05nd_case = m.method == smlc::C2dMethod::kZoh && c.name == "vcm_pade3_100k";
      EXPECT_LE(rel, mb05nd_case ? 2e-8 : kFrTol) << c.name << " " << m.key;
    }
  }
}

TEST_F(Octave, LsimStepAndMarkovParameters) {
  for (size_t i = 0; i < data().cases.size(); ++i) {
    const Case& c = data().cases[i];
    const json& a = answer_for(i);
    const StateSpace d = c.sys.is_discrete() ? c.sys : smlc::c2d(c.sys, c.sample_time_s);
    const std::string sk = c.sys.is_discrete() ? "step_d" : "step_zoh";
    const std::string pk = c.sys.is_discrete() ? "pulse_d" : "pulse_zoh";
    const double rs = max_rel_peak(our_time(d, c.nsteps, true), a.at(sk).get<std::vector<double>>(),
                                   static_cast<size_t>(c.nsteps));
    const double rp =
        max_rel_peak(our_time(d, c.nsteps, false), a.at(pk).get<std::vector<double>>(),
                     static_cast<size_t>(c.nsteps));
    report("octave", "lsim_step", c.name, rs);
    report("octave", "markov", c.name, rp);
    EXPECT_LE(rs, kTimeTol) << c.name;
    EXPECT_LE(rp, kTimeTol) << c.name;
    if (c.sys.is_discrete()) {
      const double rf = max_rel_pointwise(our_freqresp(c.sys, c.freqs_hz), complex_of(a, "fr_d"));
      report("octave", "dfreqresp", c.name, rf);
      EXPECT_LE(rf, kFrTol) << c.name;
    }
  }
}

namespace {
double num_of(const json& v) {
  if (v.is_string()) {
    return v.get<std::string>() == "inf" ? std::numeric_limits<double>::infinity()
                                         : std::numeric_limits<double>::quiet_NaN();
  }
  return v.get<double>();
}
}  // namespace

TEST_F(Octave, MarginsWhereTheDefinitionsAgree) {
  // Octave's margin: PM = min over gain crossings of 180 + arg L with arg in (-180, 180], i.e.
  // PM in (0, 360]; GM = min 1/|L| over phase crossings with -1 <= Re L < 0, else the max over
  // those with Re L < -1. Ours (DESIGN.md section 7): PM wrapped to (-180, 180], GM the minimum
  // over all phase crossings. So: Octave's PM is compared with Octave's definition evaluated
  // on our crossings (always comparable), our PM directly when every crossing has its PM in
  // (0, 180]; our GM when it is > 1 (then every phase crossing has |L| < 1 and both take the
  // same minimum).
  const json& ms = data().answer.at("margins");
  ASSERT_EQ(ms.size(), data().loops.size());
  for (size_t i = 0; i < ms.size(); ++i) {
    const Loop& l = data().loops[i];
    const json& o = ms[i];
    const smlc::StabilityMargins m = smlc::stability_margins(l.sys, 1e-3);
    const double o_pm = num_of(o.at("pm_deg"));
    const double o_wp = num_of(o.at("pm_freq_hz"));
    const double o_gm = num_of(o.at("gm"));
    const double o_wg = num_of(o.at("gm_freq_hz"));
    // Octave's PM from our crossings.
    double pm_oct_def = INFINITY;
    double wp_oct_def = NAN;
    bool all_in_0_180 = true;
    for (double fc : m.crossings_hz) {
      const std::complex<double> lc = smlc::frequency_response(l.sys, Vector::Constant(1, fc))(0);
      const double pm = 180.0 + std::arg(lc) * 180.0 / M_PI;
      if (pm > 180.0) all_in_0_180 = false;
      if (pm < pm_oct_def) {
        pm_oct_def = pm;
        wp_oct_def = fc;
      }
    }
    // Tolerances: Octave finds crossings as roots of polynomials built from the transfer
    // function's coefficients (conv of num and den), ours by bisection on the state-space
    // response. For continuous low-order loops the roots are well conditioned: 1e-9.
    // Discrete loops: Octave's gain-crossing roots sit next to the double root at z = 1 and
    // are accurate to ~1e-5 in frequency only (its crossing's residual ||L| - 1| is printed);
    // the phase crossings (GM) are not affected and stay at 1e-9.
    const double tol = l.sys.is_discrete() ? 1e-4 : 1e-9;
    const double gm_tol = 1e-9;
    if (std::isfinite(o_wp)) {
      const double resid =
          std::abs(std::abs(smlc::frequency_response(l.sys, Vector::Constant(1, o_wp))(0)) - 1.0);
      report("octave", "octave_|L|-1", l.name, resid);
    }
    const double rel_pm = std::abs(pm_oct_def - o_pm) / std::abs(o_pm);
    const double rel_wp = std::abs(wp_oct_def - o_wp) / std::abs(o_wp);
    report("octave", "margin_pm", l.name, rel_pm);
    report("octave", "margin_wpm", l.name, rel_wp);
    EXPECT_LE(rel_pm, tol) << l.name << " ours " << pm_oct_def << " octave " << o_pm;
    EXPECT_LE(rel_wp, tol) << l.name;
    if (all_in_0_180) {
      EXPECT_LE(std::abs(m.phase_margin_deg - o_pm) / std::abs(o_pm), tol) << l.name;
    }
    if (m.gain_margin > 1.0 && std::isfinite(m.gain_margin)) {
      const double rel_gm = std::abs(m.gain_margin - o_gm) / std::abs(o_gm);
      const double rel_wg = std::abs(m.gm_freq_hz - o_wg) / std::abs(o_wg);
      report("octave", "margin_gm", l.name, rel_gm);
      report("octave", "margin_wgm", l.name, rel_wg);
      EXPECT_LE(rel_gm, gm_tol) << l.name << " ours " << m.gain_margin << " octave " << o_gm;
      EXPECT_LE(rel_wg, gm_tol) << l.name;
    }
  }
}
