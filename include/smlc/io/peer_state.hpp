#pragma once
/// Saving and restoring the learned state of the peers (issue 14): the repetitive controller's
/// one-period memory and sample count, the AFC's coefficients and phase clock, so that a drive
/// keeps what it learned, as the SMLC's learned-state files do (learned_state.hpp).
///
/// Format (version 1): text, one field per line, numbers at full precision (%.17g), ending with
/// `checksum fnv1a64 <16 hex digits>` over every byte before it:
///   smlc-peer-state 1
///   kind rc | afc
///   sample_time_s (0 for the AFC: its phase clock's rate stands for T/dt), period_s,
///   fingerprint (FNV-1a 64 of the configuration and a plant description the caller passes),
///   "config <key> <value>" lines, end_config
///   rc:  N, q_half_order, kr, lead_samples, q_cutoff_hz, samples <k>, memory <L>, then L lines
///        "v <i> <value>"
///   afc: count, clock (PhaseClock::Raw), then per harmonic "h <i> <order> <mu> <phase> <a> <b>"
/// Restoring refuses (throws LearnedStateError, the controller untouched) a corrupted or
/// truncated file, another version or kind, and a file learned with another configuration or
/// plant, naming each field that differs with both values. Real-time: no.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "smlc/io/learned_state.hpp"
#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/repetitive.hpp"

namespace smlc::io {

struct PeerState {
  std::string kind;  ///< "rc" or "afc"
  double sample_time_s = 0, period_s = 0;
  std::uint64_t fingerprint = 0;
  std::vector<std::pair<std::string, std::string>> config;  ///< the fields the fingerprint hashes
  std::int64_t samples = 0;                                 ///< rc: the sample count
  std::vector<double> memory;                               ///< rc: v over N + m + 1 slots
  PhaseClock::Raw clock{};                                  ///< afc
  std::vector<double> a, b;                                 ///< afc: per harmonic
};

[[nodiscard]] PeerState capture_peer_state(const RepetitiveController<double>& c,
                                           const std::string& plant);
[[nodiscard]] PeerState capture_peer_state(const AdaptiveFeedforwardController<double>& c,
                                           const std::string& plant);
[[nodiscard]] std::string serialize_peer_state(const PeerState& s);
/// Parses and verifies a peer-state text (`source` names it in messages). Throws
/// LearnedStateError.
[[nodiscard]] PeerState parse_peer_state(std::string_view text, const std::string& source);
/// Restores a saved state into a controller initialised with the same configuration on the
/// same plant (checked against capture_peer_state(c, plant)). Throws LearnedStateError naming
/// every field that differs; the controller is then untouched.
void apply_peer_state(const PeerState& saved, RepetitiveController<double>& c,
                      const std::string& plant, const std::string& source);
void apply_peer_state(const PeerState& saved, AdaptiveFeedforwardController<double>& c,
                      const std::string& plant, const std::string& source);

}  // namespace smlc::io
