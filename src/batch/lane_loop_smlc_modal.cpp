// The batched loop of SMLC on modal-plant lane groups (lane_loop_body.hpp), compiled for three
// instruction sets. Keep this file to the loop: every line here is compiled three times.
#include "lane_loop_body.hpp"

namespace smlc::batch::detail {

SMLC_BATCH_SMLC_LOOPS(advance_smlc_modal, ModalPlant)

}  // namespace smlc::batch::detail
