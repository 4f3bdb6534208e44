// Our LTI toolkit against SciPy (Debian's python3-scipy), computed at test time by
// tests/oracle/scipy_oracle.py from the same state-space matrices. Realisation-independent
// quantities only: frequency responses, step responses, Markov parameters (unit-pulse
// responses), Pade coefficients. Fails (does not skip) when python3-scipy is missing.
#include "oracle/oracle_common.hpp"

using namespace oracle;

namespace {

struct ScipyData {
  std::vector<Case> cases;
  json answer;
  std::string error;
};

ScipyData& data() {
  static ScipyData d = [] {
    ScipyData r;
    r.cases = cases(/*include_pade_delay=*/true);
    json req;
    req["systems"] = json::array();
    for (const Case& c : r.cases) req["systems"].push_back(case_json(c, {"zoh", "tustin"}));
    req["pade"] = json::array();
    for (int n = 1; n <= 10; ++n) {
      for (double td : {88e-6, 1e-3, 1.0}) req["pade"].push_back({{"delay_s", td}, {"order", n}});
    }
    const auto dir = exchange_dir("scipy");
    const auto in = dir / "request.json";
    const auto out = dir / "answer.json";
    std::ofstream(in) << req.dump();
    const std::string script = std::string(SMLC_SOURCE_DIR) + "/tests/oracle/scipy_oracle.py";
    const auto [rc, log] =
        run("/usr/bin/python3 " + script + " " + in.string() + " " + out.string());
    if (rc != 0) {
      r.error = "scipy oracle failed (exit " + std::to_string(rc) +
                "; install python3-scipy with scripts/setup.sh): " + log;
    } else {
      r.answer = read_json(out);
    }
    std::filesystem::remove_all(dir);
    return r;
  }();
  return d;
}

const json& answer_for(const std::string& name) { return data().answer.at("systems").at(name); }

/// Frequency responses are compared two ways:
/// 1. against SciPy's linear algebra on the same (SciPy-discretised) matrices,
///    C (xI - A)^-1 B + D by scipy.linalg.solve: tolerance 1e-9 relative (issue 2). Both sides
///    are backward stable; (xI - A) has condition numbers up to ~1e5 on our grids (the VCM's
///    double integrator at 1 Hz, poles near z = 1 at 100 kHz), i.e. ~1e-11, so 1e-9 leaves
///    two digits of headroom;
/// 2. against signal.freqresp / dfreqresp, which for a StateSpace go through ss2zpk, i.e.
///    through polynomial coefficients (for the VCM they span 1e40) whose roots are
///    ill-conditioned: SciPy's own two answers then differ by up to 1e-3 relative (VCM with
///    Pade at 100 kHz). We require our distance to freqresp to be within twice SciPy's own
///    internal disagreement plus 1e-9: we cannot be checked more tightly than the oracle is
///    self-consistent.
/// keep: how many leading points to compare (all by default).
void check_fr(const std::string& quantity, const std::string& name,
              std::vector<std::complex<double>> ours, const json& a, const std::string& key,
              size_t keep = SIZE_MAX) {
  auto zpk = complex_of(a, key);
  auto solve = complex_of(a, key + "_solve");
  if (keep < ours.size()) {
    ours.resize(keep);
    zpk.resize(keep);
    solve.resize(keep);
  }
  const double rel_solve = max_rel_pointwise(ours, solve);
  const double rel_zpk = max_rel_pointwise(ours, zpk);
  const double internal = max_rel_pointwise(zpk, solve);
  report("scipy", quantity + "/solve", name, rel_solve);
  report("scipy", quantity + "/zpk", name, rel_zpk);
  report("scipy", quantity + "/self", name, internal);
  EXPECT_LE(rel_solve, 1e-9) << name << " " << quantity << " against scipy.linalg.solve";
  EXPECT_LE(rel_zpk, 2 * internal + 1e-9) << name << " " << quantity << " against freqresp";
}

/// Time responses: relative to each response's peak. Tolerance 1e-9: dlsim and ours run the
/// same recursion on matrices (ours vs cont2discrete's expm) that agree to ~1e-14; the
/// recursion over <= 400 steps of stable or marginally stable (integrator) systems adds at
/// most ~n eps of the peak.
constexpr double kTimeTol = 1e-9;

}  // namespace

class Scipy : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(data().error.empty()) << data().error; }
};

TEST_F(Scipy, ContinuousFrequencyResponse) {
  for (const Case& c : data().cases) {
    if (c.sys.is_discrete()) continue;
    check_fr("freqresp", c.name, our_freqresp(c.sys, c.freqs_hz), answer_for(c.name), "fr_c");
  }
}

TEST_F(Scipy, ZohAndTustinFrequencyResponse) {
  for (const Case& c : data().cases) {
    if (c.sys.is_discrete()) continue;
    for (const auto& [method, m] :
         {std::pair{"zoh", smlc::C2dMethod::kZoh}, std::pair{"tustin", smlc::C2dMethod::kTustin}}) {
      const StateSpace d = smlc::c2d(c.sys, c.sample_time_s, m);
      // Tustin maps s = inf to z = -1: a system of relative degree r gets an r-fold zero there,
      // so near Nyquist |G| -> 0 and any evaluation's relative error grows as eps/|1+z|^r
      // (1e-9 at 1 Hz below Nyquist on the 2nd-order resonance, both for SciPy and for us,
      // against the closed form G_c(j (2/T) tan(w T/2))). Tustin is compared up to
      // 0.9 Nyquist (|1+z| >= 0.31); the grids are ascending and SISO/MIMO blocks are
      // [nf][p][m], so the first points are the low frequencies.
      size_t keep = SIZE_MAX;
      if (m == smlc::C2dMethod::kTustin) {
        const double fmax = 0.9 * 0.5 / c.sample_time_s;
        size_t nf = 0;
        while (nf < c.freqs_d_hz.size() && c.freqs_d_hz[nf] <= fmax) ++nf;
        keep = nf * static_cast<size_t>(c.sys.ninputs() * c.sys.noutputs());
      }
      check_fr(std::string("dfreqresp_") + method, c.name, our_freqresp(d, c.freqs_d_hz),
               answer_for(c.name), std::string("fr_") + method, keep);
    }
  }
}

TEST_F(Scipy, ZohStepAndMarkovParameters) {
  for (const Case& c : data().cases) {
    if (c.sys.is_discrete()) continue;
    const StateSpace d = smlc::c2d(c.sys, c.sample_time_s);
    const json& a = answer_for(c.name);
    const double rs =
        max_rel_peak(our_time(d, c.nsteps, true), a.at("step_zoh").get<std::vector<double>>(),
                     static_cast<size_t>(c.nsteps));
    const double rp =
        max_rel_peak(our_time(d, c.nsteps, false), a.at("pulse_zoh").get<std::vector<double>>(),
                     static_cast<size_t>(c.nsteps));
    report("scipy", "dlsim_step", c.name, rs);
    report("scipy", "markov", c.name, rp);
    EXPECT_LE(rs, kTimeTol) << c.name;
    EXPECT_LE(rp, kTimeTol) << c.name;
  }
}

TEST_F(Scipy, DiscreteSystemsAsGiven) {
  for (const Case& c : data().cases) {
    if (!c.sys.is_discrete()) continue;
    const json& a = answer_for(c.name);
    check_fr("dfreqresp", c.name, our_freqresp(c.sys, c.freqs_hz), a, "fr_d");
    const double rs =
        max_rel_peak(our_time(c.sys, c.nsteps, true), a.at("step_d").get<std::vector<double>>(),
                     static_cast<size_t>(c.nsteps));
    const double rp =
        max_rel_peak(our_time(c.sys, c.nsteps, false), a.at("pulse_d").get<std::vector<double>>(),
                     static_cast<size_t>(c.nsteps));
    report("scipy", "dlsim_step", c.name, rs);
    report("scipy", "markov", c.name, rp);
    EXPECT_LE(rs, kTimeTol) << c.name;
    EXPECT_LE(rp, kTimeTol) << c.name;
  }
}

TEST_F(Scipy, PadeCoefficients) {
  double worst_exact = 0;
  double worst_scipy = 0;
  for (const json& p : data().answer.at("pade")) {
    const int order = p.at("order");
    const smlc::TransferFunction ours = smlc::pade(p.at("delay_s"), order);
    double ours_exact = 0;
    double ours_scipy = 0;
    double scipy_exact = 0;
    for (const char* part : {"num", "den"}) {
      const std::vector<double> sc = p.at(part).get<std::vector<double>>();
      const std::vector<double> ex = p.at(std::string("exact_") + part).get<std::vector<double>>();
      const Vector& o = std::string(part) == "num" ? ours.num() : ours.den();
      ASSERT_EQ(static_cast<size_t>(o.size()), sc.size());
      for (size_t k = 0; k < sc.size(); ++k) {
        const double ok = o(static_cast<Eigen::Index>(k));
        ours_exact = std::max(ours_exact, std::abs(ok - ex[k]) / std::abs(ex[k]));
        ours_scipy = std::max(ours_scipy, std::abs(ok - sc[k]) / std::abs(sc[k]));
        scipy_exact = std::max(scipy_exact, std::abs(sc[k] - ex[k]) / std::abs(ex[k]));
      }
    }
    // Ours against the exact rationals: the factorial recurrence and pow round ~2n times:
    // 1e-14 relative.
    EXPECT_LE(ours_exact, 1e-14) << "order " << order << " delay " << p.at("delay_s");
    // Ours against scipy.interpolate.pade: its (2n+1) Toeplitz solve is ill-conditioned
    // (SciPy's own LinAlgWarning: rcond down to 1e-100 with 88 us), its error against the
    // exact rationals reaches 4e-6 at order 10. Within 1e-9 where SciPy itself is within
    // 1e-10 of exact (orders <= 7); else within twice SciPy's own error plus 1e-13.
    if (scipy_exact <= 1e-10) {
      EXPECT_LE(ours_scipy, 1e-9) << "order " << order;
    } else {
      EXPECT_LE(ours_scipy, 2 * scipy_exact + 1e-13) << "order " << order;
    }
    if (order <= 7) {
      EXPECT_LE(ours_scipy, 1e-9) << "order " << order;
    }
    worst_exact = std::max(worst_exact, ours_exact);
    worst_scipy = std::max(worst_scipy, ours_scipy);
  }
  report("scipy", "pade/exact", "orders 1..10", worst_exact);
  report("scipy", "pade/scipy", "orders 1..10", worst_scipy);
}
