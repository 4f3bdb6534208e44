// The batched loop of PD/PID lane groups (lane_loop_body.hpp, both plant realisations),
// compiled for three instruction sets. Keep this file to the loop.
#include "lane_loop_body.hpp"

namespace smlc::batch::detail {

// PD/PID at W lanes on plant kind P. (The attributes go on a function of this file's own: on
// advance_block, declared in lane_loop.hpp without them, C++ would make it another version of
// a multiversioned function.)
#define SMLC_BATCH_PID_LOOP_AT(W, ATTR, P)                                               \
  namespace {                                                                            \
  ATTR void advance_pid(Group<W, Pid<W>, P<W>>& g, std::int64_t n, const BlockIo<W>& io, \
                        BlockAccount<W>& acc) noexcept {                                 \
    advance<0>(g, n, io, acc);                                                           \
  }                                                                                      \
  }                                                                                      \
  void advance_block(Group<W, Pid<W>, P<W>>& g, std::int64_t n, const BlockIo<W>& io,    \
                     BlockAccount<W>& acc) noexcept {                                    \
    advance_pid(g, n, io, acc);                                                          \
  }

SMLC_BATCH_VERSIONS(SMLC_BATCH_PID_LOOP_AT, DensePlant)
SMLC_BATCH_VERSIONS(SMLC_BATCH_PID_LOOP_AT, ModalPlant)

}  // namespace smlc::batch::detail
