// The bridge to scripts/plot_paper.py: one or more Python processes, each drawing a share of
// the figures.
#include <array>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "smlc/io/files.hpp"
#include "smlc/reproduce/reproduce.hpp"

namespace smlc::reproduce {
namespace {

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  q += '\'';
  return q;
}

}  // namespace

void render_plots(const std::filesystem::path& dir, const std::vector<std::string>& ids,
                  int processes) {
  if (ids.empty()) return;
  const std::filesystem::path script = io::data_dir() / "scripts" / "plot_paper.py";
  processes = std::max(1, std::min<int>(processes, static_cast<int>(ids.size())));
  // Deal the figures round-robin in their (roughly cost-sorted) order.
  std::vector<std::vector<std::string>> share(static_cast<std::size_t>(processes));
  for (std::size_t i = 0; i < ids.size(); ++i) share[i % share.size()].push_back(ids[i]);
  std::vector<std::string> errors(share.size());
  auto run = [&](std::size_t k) {
    // append() rather than operator+ chains: GCC 12 warns falsely (-Wrestrict) on those.
    std::string cmd = "MPLBACKEND=Agg /usr/bin/python3 ";
    cmd.append(quote(script.string())).append(" ").append(quote(dir.string()));
    for (const auto& id : share[k]) cmd.append(" ").append(quote(id));
    cmd.append(" 2>&1");
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) {
      errors[k] = "cannot start /usr/bin/python3 for plot_paper.py";
      return;
    }
    std::string output;
    std::array<char, 512> buf{};
    while (std::fgets(buf.data(), buf.size(), pipe)) output += buf.data();
    if (::pclose(pipe) != 0) errors[k] = "plot_paper.py failed: " + output;
  };
  std::vector<std::thread> pool;
  for (std::size_t k = 1; k < share.size(); ++k) pool.emplace_back(run, k);
  run(0);
  for (auto& t : pool) t.join();
  std::string all;
  for (const auto& e : errors) all += e;
  if (!all.empty()) throw std::runtime_error(all);
}

}  // namespace smlc::reproduce
