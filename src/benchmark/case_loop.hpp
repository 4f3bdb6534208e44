#pragma once
// The IEEJ benchmark's sample loop, written once for a scalar (one case: simulate_case) and for
// SIMD lanes (W cases at once, one per lane: simulate_cases), with the same operations in the
// same order per lane, so that a lane gives the bits of the scalar run of its case (the kernel's
// rule, smlc/kernel/simd_lanes.hpp). The random streams stay per case (one generator per lane),
// drawn in the scalar run's order. Private to src/benchmark/.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "smlc/benchmark/ieej.hpp"
#include "smlc/disturbance/random.hpp"
#include "smlc/kernel/simd_lanes.hpp"

namespace smlc::ieej::detail {

inline constexpr double kSensorSigma = 0.015;    // track per Ts sample
inline constexpr double kForceSigma = 1.414e-4;  // A per Tu sample
inline constexpr double kDivergedTrack = 1e3;    // |PES| beyond this: the loop diverged
inline constexpr std::array<double, 9> kFlutterAmp = {.09, .17, .20, .17, .06, .09, .06, .06, .12};

// A second-order block x+ = Phi x + g0 u + g1 u_prev, y = c0 x0 + c1 x1.
template <typename S>
struct Mode {
  S p00, p01, p10, p11, g00, g01, g10, g11, c0, c1;
};

struct Notch {
  double a00, a01, b0, c0, c1, d;
};
inline constexpr std::array<Notch, 4> kNotches = {
    {{1.606, -0.8177, 0.935, -0.1059, 0.1206, 0.935},
     {1.533, -0.8506, 0.9308, -0.1097, 0.1333, 0.9308},
     {0.8627, -0.4936, 0.7434, -0.2204, 0.4382, 0.7434},
     {0.2247, -0.4117, 0.6945, 0.01887, 0.5033, 0.6945}}};
inline constexpr double kPidB0 = 72.0 / 1665.0, kPidB1 = -141.95 / 1665.0, kPidB2 = 70.0 / 1665.0;

// What one case brings to the loop (simulate.cpp's setup_case: allocates): its plant modes,
// its repeatable runout per sector, its random streams.
struct CaseSetup {
  std::array<Mode<double>, kModes> modes{};
  std::vector<double> rro;
  PortableNormal sensor, force;
  std::array<PortableNormal, 9> flutter;
};
// The plug-in's part, the same for every lane (null: the baseline).
struct PluginSetup {
  Regressor reg;
  double kl_dt = 0, leak_dt = 0;
  int lead = 0;
};

// The loop over `total` samples for W = lanes::width_v<S> cases (cs[l], their streams advanced),
// the PES of lane l written to pes[l][k] until the lane diverged; stopped[l]: the sample at which
// it did (-1: never). `flutter`: the nine flutter filters (the same for every case). Allocates
// the plug-in's coefficients before the sample loop (std::bad_alloc passes through); the sample
// loop itself does not allocate.
template <typename S>
void run_loop(const std::array<CaseSetup*, lanes::width_v<S>>& cs, const PluginSetup* plugin,
              const std::array<Mode<double>, 9>& flutter, bool noise, long total,
              const std::array<double*, lanes::width_v<S>>& pes,
              std::array<long, lanes::width_v<S>>& stopped) {
  constexpr int W = lanes::width_v<S>;
  // Lane l's values of each coefficient and stream.
  std::array<Mode<S>, kModes> modes{};
  for (std::size_t i = 0; i < static_cast<std::size_t>(kModes); ++i) {
    for (int l = 0; l < W; ++l) {
      const Mode<double>& q = cs[static_cast<std::size_t>(l)]->modes[i];
      Mode<S>& m = modes[i];
      for (auto [to, from] :
           {std::pair{&m.p00, q.p00}, std::pair{&m.p01, q.p01}, std::pair{&m.p10, q.p10},
            std::pair{&m.p11, q.p11}, std::pair{&m.g00, q.g00}, std::pair{&m.g01, q.g01},
            std::pair{&m.g10, q.g10}, std::pair{&m.g11, q.g11}}) {
        lanes::set_lane(*to, l, from);
      }
    }
  }
  std::array<S, kSectors> rro{};
  for (std::size_t k = 0; k < static_cast<std::size_t>(kSectors); ++k) {
    for (int l = 0; l < W; ++l) lanes::set_lane(rro[k], l, cs[static_cast<std::size_t>(l)]->rro[k]);
  }
  // Each stream's W generators, one per lane, drawn together (PortableNormal::next).
  const auto streams = [&cs](auto of) {
    std::array<PortableNormal*, W> g{};
    for (std::size_t l = 0; l < static_cast<std::size_t>(W); ++l) g[l] = &of(*cs[l]);
    return g;
  };
  std::array<std::array<PortableNormal*, W>, 9> flutter_rng{};
  for (std::size_t f = 0; f < 9; ++f) {
    flutter_rng[f] = streams([f](CaseSetup& c) -> PortableNormal& { return c.flutter[f]; });
  }
  const auto sensor = streams([](CaseSetup& c) -> PortableNormal& { return c.sensor; });
  const auto force = streams([](CaseSetup& c) -> PortableNormal& { return c.force; });
  const auto draw = [](const std::array<PortableNormal*, W>& g) {
    return PortableNormal::next<S>(g);
  };
  std::vector<S> coeff(plugin ? static_cast<std::size_t>(plugin->reg.N) : 0, S(0.0));
  std::array<S, 2 * kModes> x{};
  std::array<S, 18> xf{};
  std::array<S, 8> xn{};
  S u_prev(0.0), s1(0.0), s2(0.0);
  stopped.fill(-1);
  int running = W;
  for (long k = 0; k < total; ++k) {
    const int sector = static_cast<int>(k % kSectors);
    S y(0.0);
    for (int i = 0; i < kModes; ++i) y += x[static_cast<std::size_t>(2 * i)];
    S fl(0.0), sn(0.0);
    if (noise) {
      for (std::size_t f = 0; f < 9; ++f) {
        const Mode<double>& q = flutter[f];
        S& a = xf[2 * f];
        S& b = xf[2 * f + 1];
        fl += q.c0 * a + q.c1 * b;
        const S u = kFlutterAmp[f] * draw(flutter_rng[f]);
        const S a2 = q.p00 * a + q.p01 * b + q.g00 * u;
        b = q.p10 * a + q.p11 * b + q.g01 * u;
        a = a2;
      }
      sn = kSensorSigma * draw(sensor);
    }
    const S p = y + fl + sn + rro[static_cast<std::size_t>(sector)];
    for (int l = 0; l < W; ++l) {
      const auto ul = static_cast<std::size_t>(l);
      if (stopped[ul] >= 0) continue;
      const double pl = lanes::get_lane(p, l);
      pes[ul][k] = pl;
      if (!std::isfinite(pl) || std::abs(pl) > kDivergedTrack) {
        stopped[ul] = k;
        --running;
      }
    }
    if (running == 0) break;
    const S e = -p;
    // PID, transposed direct form II of (b0 + b1 z^-1 + b2 z^-2) / (1 - z^-1).
    const S u_pid = kPidB0 * e + s1;
    s1 = kPidB1 * e + u_pid + s2;
    s2 = kPidB2 * e;
    S w(0.0);
    if (plugin) {
      const Regressor& reg = plugin->reg;
      const std::size_t now = static_cast<std::size_t>(sector * reg.active);
      for (int a = 0; a < reg.active; ++a) {
        w += coeff[static_cast<std::size_t>(reg.first[now + a])] * reg.z[now + a];
      }
      // c_i <- c_i - K_L dt z_i(t - lead dt) s, with s = -u_pid (the map w -> u_pid is -T).
      const std::size_t lag =
          static_cast<std::size_t>((sector - plugin->lead + kSectors) % kSectors * reg.active);
      for (int a = 0; a < reg.active; ++a) {
        S& c = coeff[static_cast<std::size_t>(reg.first[lag + a])];
        const double z = reg.z[lag + a];
        c += plugin->kl_dt * z * u_pid - plugin->leak_dt * z * c;
      }
    }
    const S v = u_pid + w;
    for (int sub = 0; sub < 2; ++sub) {
      S in = v;
      for (std::size_t j = 0; j < 4; ++j) {
        const Notch& q = kNotches[j];
        const S out = q.c0 * xn[2 * j] + q.c1 * xn[2 * j + 1] + q.d * in;
        const S x0 = q.a00 * xn[2 * j] + q.a01 * xn[2 * j + 1] + q.b0 * in;
        xn[2 * j + 1] = xn[2 * j];
        xn[2 * j] = x0;
        in = out;
      }
      const S u = in + (noise ? kForceSigma * draw(force) : S(0.0));
      for (std::size_t i = 0; i < static_cast<std::size_t>(kModes); ++i) {
        const Mode<S>& q = modes[i];
        const S a = x[2 * i], b = x[2 * i + 1];
        x[2 * i] = q.p00 * a + q.p01 * b + q.g00 * u + q.g10 * u_prev;
        x[2 * i + 1] = q.p10 * a + q.p11 * b + q.g01 * u + q.g11 * u_prev;
      }
      u_prev = u;
    }
  }
}

// The loop of W = 8, 4 and 2 lanes, each compiled for its instruction set (AVX-512, AVX2,
// baseline: one register per value, as the batched engine's, src/batch/lane_loop.hpp), in
// simulate_lanes.cpp; the sanitizer build compiles the 2-lane one only, at the baseline.
void run_loop_lanes(const std::array<CaseSetup*, 8>& cs, const PluginSetup* plugin,
                    const std::array<Mode<double>, 9>& flutter, bool noise, long total,
                    const std::array<double*, 8>& pes, std::array<long, 8>& stopped);
void run_loop_lanes(const std::array<CaseSetup*, 4>& cs, const PluginSetup* plugin,
                    const std::array<Mode<double>, 9>& flutter, bool noise, long total,
                    const std::array<double*, 4>& pes, std::array<long, 4>& stopped);
void run_loop_lanes(const std::array<CaseSetup*, 2>& cs, const PluginSetup* plugin,
                    const std::array<Mode<double>, 9>& flutter, bool noise, long total,
                    const std::array<double*, 2>& pes, std::array<long, 2>& stopped);

}  // namespace smlc::ieej::detail
