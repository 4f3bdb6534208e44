#pragma once
// SIGINT and SIGTERM: the temporaries in progress are removed and the plotting children ended
// (io::remove_temporaries), then smlc exits 130 (SIGINT) or 143 (SIGTERM). The signals are
// blocked in every thread and taken by one thread that waits for them (sigwait), so the
// clean-up runs as ordinary code, never in a signal handler.
#include <atomic>

namespace smlc::cli {

/// Call first in main, before any thread starts (threads inherit the blocked mask).
void install_signal_cleanup();

/// While set (non-null), the first SIGINT only sets *flag (a sweep then stops starting runs and
/// writes its partial table); a second SIGINT, or SIGTERM, ends the process as above.
void set_soft_interrupt(std::atomic<bool>* flag) noexcept;

}  // namespace smlc::cli
