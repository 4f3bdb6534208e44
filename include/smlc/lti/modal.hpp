#pragma once
/// The modal (block-diagonal) realisation of a SISO discrete system, for the fast plant stepper
/// of smlc/kernel/modal_stepper.hpp. Real-time: no (setup; Eigen).
#include <string>

#include "smlc/kernel/modal_stepper.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc {

/// What modal_form() found.
struct ModalReport {
  bool ok = false;
  std::string reason;           ///< why not, when !ok (the dense stepper is then used)
  double transform_cond = 0.0;  ///< 2-norm condition of V without the balancing (U S)
  double impulse_error = 0.0;   ///< max |h_modal - h_dense| / max |h_dense| over the check
};

/// Block-diagonalises (A, B, C) of a SISO system with 1..2 MaxBlocks states: balancing
/// (D^-1 A D, D powers of two), the real Schur form D^-1 A D = U T U^T, then the diagonal blocks
/// are decoupled one group at a time by Sylvester equations (the greedy method of MATLAB's bdschur:
/// a group whose coupling to the rest would need a transform entry above 1e4 takes the next block
/// in); every group must end with at most two states (a complex pair, or two close real poles such
/// as the rigid body's double pole). The result is checked: the impulse responses C A^k B of the
/// two realisations for k < 1000 must agree to 1e-10 of their peak (the modal arithmetic rounds
/// differently; the check bounds how much the change of coordinates itself may cost). D is ignored
/// (the harness's plants are strictly proper). On failure `out` is unspecified and the report says
/// why.
template <int MaxBlocks = 8>
ModalReport modal_form(const Matrix& a, const Matrix& b, const Matrix& c,
                       ModalForm<MaxBlocks>& out);

inline ModalReport modal_form(const StateSpace& sys, ModalForm<8>& out) {
  return modal_form<8>(sys.A(), sys.B(), sys.C(), out);
}

/// The bits of a realisation: its matrices' sizes and entries and its sample time, as bytes.
/// Two systems with the same key have the same modal form (a sweep runs one plant in many
/// runs; the batch and the simulator compute its form once).
std::string realisation_key(const StateSpace& sys);

extern template ModalReport modal_form<8>(const Matrix&, const Matrix&, const Matrix&,
                                          ModalForm<8>&);

}  // namespace smlc
