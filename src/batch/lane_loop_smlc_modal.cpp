// The batched loop of SMLC on modal-plant lane groups (lane_loop_body.hpp), compiled for three
// instruction sets. Keep this file to the loop: every line here is compiled three times.
#include "lane_loop_body.hpp"

namespace smlc::batch::detail {
namespace {

SMLC_BATCH_CLONES void advance_smlc_modal(Group<Smlc, ModalPlant>& g, std::int64_t n,
                                          const BlockIo& io, BlockAccount& acc) noexcept {
  advance_any(g, n, io, acc);
}

}  // namespace

void advance_block(Group<Smlc, ModalPlant>& g, std::int64_t n, const BlockIo& io,
                   BlockAccount& acc) noexcept {
  advance_smlc_modal(g, n, io, acc);
}

}  // namespace smlc::batch::detail
