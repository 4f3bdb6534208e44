#include "signals.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstring>
#include <thread>

#include "smlc/io/files.hpp"

namespace smlc::cli {
namespace {

std::atomic<std::atomic<bool>*> g_soft{nullptr};

void say(const char* text) {
  const std::size_t n = std::strlen(text);
  (void)!::write(2, text, n);
}

}  // namespace

void set_soft_interrupt(std::atomic<bool>* flag) noexcept { g_soft.store(flag); }

void install_signal_cleanup() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) return;  // the default dispositions stay
  std::thread([set] {
    for (;;) {
      int sig = 0;
      if (sigwait(&set, &sig) != 0) continue;
      std::atomic<bool>* soft = g_soft.load();
      if (sig == SIGINT && soft && !soft->load()) {
        soft->store(true);
        continue;
      }
      say(sig == SIGINT ? "\nsmlc: interrupted (SIGINT): removing temporary files, ending the "
                          "plot processes\n"
                        : "\nsmlc: terminated (SIGTERM): removing temporary files, ending the "
                          "plot processes\n");
      io::remove_temporaries();
      ::_exit(128 + sig);
    }
  }).detach();
}

}  // namespace smlc::cli
