// The batched loop of PD/PID lane groups (lane_loop_body.hpp, both plant realisations),
// compiled for three instruction sets. Keep this file to the loop.
#include "lane_loop_body.hpp"

namespace smlc::batch::detail {
namespace {

SMLC_BATCH_VERSIONS(advance_pid_dense,
                    (Group<Pid, DensePlant> & g, std::int64_t n, const BlockIo& io,
                     BlockAccount& acc),
                    advance<0>(g, n, io, acc))
SMLC_BATCH_VERSIONS(advance_pid_modal,
                    (Group<Pid, ModalPlant> & g, std::int64_t n, const BlockIo& io,
                     BlockAccount& acc),
                    advance<0>(g, n, io, acc))

}  // namespace

void advance_block(Group<Pid, DensePlant>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc,
                   Isa isa) noexcept {
  SMLC_BATCH_PICK(advance_pid_dense, isa, (g, n, io, acc));
}
void advance_block(Group<Pid, ModalPlant>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc,
                   Isa isa) noexcept {
  SMLC_BATCH_PICK(advance_pid_modal, isa, (g, n, io, acc));
}

}  // namespace smlc::batch::detail
