// The bridge to scripts/plot_paper.py: a pool of long-lived Python processes, each importing
// matplotlib once and drawing the figures it is handed one by one (protocol of --serve: one
// scenario id a line in, "ok ID" or "error ID MESSAGE" a line out).
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "smlc/io/files.hpp"
#include "smlc/reproduce/reproduce.hpp"

namespace smlc::reproduce {
namespace fs = std::filesystem;

namespace {

// One Python process, talked to over a socket pair (its stdin and stdout): a socket, so a
// write to a process that died fails with EPIPE (MSG_NOSIGNAL) instead of raising SIGPIPE.
struct Process {
  pid_t pid = -1;
  int fd = -1;
  std::string start_error;  ///< why it could not be started
  std::string pending;      ///< bytes read after the last complete line

  void start(const fs::path& script, const fs::path& dir) {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      start_error = std::string("cannot create a socket pair: ") + std::strerror(errno);
      return;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, sv[1], 0);
    posix_spawn_file_actions_adddup2(&actions, sv[1], 1);
    const std::string s = script.string();
    // Its own process group, ended by io::remove_temporaries() when smlc is interrupted.
    int rc = 0;
    pid = io::spawn_child({"/usr/bin/python3", s, "--serve", dir.string()}, &actions, rc);
    posix_spawn_file_actions_destroy(&actions);
    ::close(sv[1]);
    if (rc != 0) {
      ::close(sv[0]);
      pid = -1;
      start_error = "cannot start /usr/bin/python3 " + s + ": " + std::strerror(rc);
      return;
    }
    fd = sv[0];
  }

  bool send_line(const std::string& line) {
    const std::string msg = line + "\n";
    std::size_t off = 0;
    while (off < msg.size()) {
      const ssize_t n = ::send(fd, msg.data() + off, msg.size() - off, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      off += static_cast<std::size_t>(n);
    }
    return true;
  }

  /// The next line (without '\n'); false at the end of the stream.
  bool read_line(std::string& line) {
    while (true) {
      const auto eol = pending.find('\n');
      if (eol != std::string::npos) {
        line = pending.substr(0, eol);
        pending.erase(0, eol + 1);
        return true;
      }
      char buf[4096];
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return false;
      pending.append(buf, static_cast<std::size_t>(n));
    }
  }

  /// Ends the conversation: EOF on its stdin, then waits. Returns a message unless it exited 0.
  std::string stop() {
    if (pid < 0) return "";
    ::shutdown(fd, SHUT_WR);
    for (std::string line; read_line(line);) {
    }
    ::close(fd);
    fd = -1;
    const int status = io::end_child(pid);
    pid = -1;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
    return WIFEXITED(status) ? "plot_paper.py exited with status " +
                                   std::to_string(WEXITSTATUS(status)) + " (see its messages above)"
                             : "plot_paper.py ended by signal " + std::to_string(WTERMSIG(status));
  }
};

}  // namespace

struct PlotBatch::State {
  fs::path dir;
  std::mutex mu;
  std::condition_variable cv;
  std::deque<std::string> queue;
  bool closing = false;
  bool finished = false;
  std::vector<std::string> errors;
  std::vector<Process> processes;
  std::vector<std::thread> threads;
  std::function<void(const std::string&, bool)> drawn;

  void error(const std::string& e) {
    std::lock_guard<std::mutex> lock(mu);
    errors.push_back(e);
  }

  // A process's thread: hands it the next queued scenario until the queue is closed and empty,
  // or the process is gone (what is left goes to the others).
  void serve(Process& p) {
    if (p.pid < 0) {
      error(p.start_error);
      return;
    }
    while (true) {
      std::string id;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return closing || !queue.empty(); });
        if (queue.empty()) break;
        id = std::move(queue.front());
        queue.pop_front();
      }
      std::string reply;
      if (!p.send_line(id) || !p.read_line(reply)) {
        error("plot_paper.py ended while drawing " + id);
        break;
      }
      const bool ok = reply == "ok " + id;
      if (!ok) {
        const std::string prefix = "error " + id + " ";
        error("plot_paper.py failed on " + id + ": " +
              (reply.rfind(prefix, 0) == 0 ? reply.substr(prefix.size()) : reply));
      }
      if (drawn) {
        std::lock_guard<std::mutex> lock(mu);
        drawn(id, ok);
      }
    }
    if (const std::string e = p.stop(); !e.empty()) error(e);
  }

  void join() {
    {
      std::lock_guard<std::mutex> lock(mu);
      closing = true;
    }
    cv.notify_all();
    for (auto& t : threads) t.join();
    threads.clear();
    finished = true;
  }
};

PlotBatch::PlotBatch(fs::path dir, int processes,
                     std::function<void(const std::string&, bool)> drawn)
    : state_(std::make_unique<State>()) {
  state_->dir = std::move(dir);
  state_->drawn = std::move(drawn);
  const fs::path script = io::data_dir() / "scripts" / "plot_paper.py";
  state_->processes.resize(static_cast<std::size_t>(std::max(1, processes)));
  for (Process& p : state_->processes) p.start(script, state_->dir);
  for (Process& p : state_->processes) {
    state_->threads.emplace_back([this, &p] { state_->serve(p); });
  }
}

PlotBatch::~PlotBatch() {
  if (!state_->finished) state_->join();
}

void PlotBatch::submit(const std::string& id) {
  {
    std::lock_guard<std::mutex> lock(state_->mu);
    state_->queue.push_back(id);
  }
  state_->cv.notify_one();
}

void PlotBatch::finish() {
  state_->join();
  std::string all;
  for (const auto& e : state_->errors) all += e + "\n";
  for (const auto& id : state_->queue) all += "plot of " + id + " not drawn (no process left)\n";
  state_->errors.clear();
  state_->queue.clear();
  if (!all.empty()) throw std::runtime_error(all);
}

void render_plots(const fs::path& dir, const std::vector<std::string>& ids, int processes) {
  if (ids.empty()) return;
  PlotBatch batch(dir, std::min<int>(processes, static_cast<int>(ids.size())));
  for (const auto& id : ids) batch.submit(id);
  batch.finish();
}

}  // namespace smlc::reproduce
