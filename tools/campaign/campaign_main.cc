// stride-campaign: success rates over many randomised, seeded episodes of the firmware
// against the simulated robot (campaign.h). Episodes run in forked worker processes (each
// episode is a fresh firmware + Simbody world in a process of its own, so a crash costs
// one episode), on --jobs cores and, under mpirun, on every rank; rank 0 gathers and
// writes episodes.csv, summary.json and the plots.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#ifdef STRIDE_CAMPAIGN_MPI
#include <mpi.h>
#endif

#include "campaign.h"
#include "runner.h"
#include "stride/firmware/core_tables.h"

extern char** environ;

namespace cg = stride::campaign;
namespace ex = stride::experiments;
namespace sh = stride::simhost;
using nlohmann::json;

namespace {

ex::StandKind stand_of(const std::string& s) {
  return s == "core-pd"   ? ex::StandKind::kCorePd
         : s == "posture" ? ex::StandKind::kPosture
                          : ex::StandKind::kPolicy;
}

/// The embedded tables built with the campaign's firmware configuration, validated once per
/// process before any episode (the workers inherit them on fork).
std::unique_ptr<stride::firmware::CoreTables> g_tables;
const stride::firmware::CoreTables& tables() { return *g_tables; }

/// Runs episode `index` in this process (trace every `trace_every` periods).
std::optional<stride::firmware::WalkPlanner> planner_of(const std::string& name) {
  if (name == "dcm") return stride::firmware::WalkPlanner::kDcm;
  if (name == "ics") return stride::firmware::WalkPlanner::kIcs;
  return std::nullopt;
}

cg::Outcome run_episode(const cg::Campaign& c, std::uint64_t seed, long index, const std::string& fw,
                        int trace_every = cg::kTraceEvery, ex::RunResult* keep = nullptr,
                        sh::Scenario* keep_sc = nullptr) {
  cg::Outcome o;
  o.index = index;
  cg::Episode ep;
  sh::Scenario sc;
  std::string err;
  if (!cg::generate(c, seed, index, ep, &err) || !cg::episode_scenario(c, ep, sc, &err)) {
    o.outcome = o.cls = "error";
    o.cause = err;
    return o;
  }
  ex::RunOptions opt;
  opt.firmware_config = fw;
  opt.stand = stand_of(c.stand);
  opt.planner = planner_of(c.planner);
  opt.trace_every = trace_every;
  opt.tables = &tables();
  ex::RunResult r;
  if (!ex::run(sc, opt, &r, &err)) {
    o.outcome = o.cls = "error";
    o.cause = err;
    return o;
  }
  o = cg::measure(ep, r);
  o.success = cg::succeeded(c, ep, o);
  if (keep != nullptr) *keep = std::move(r);
  if (keep_sc != nullptr) *keep_sc = sc;
  return o;
}

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

bool read_all(int fd, char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

struct Worker {
  pid_t pid = -1;
  int to = -1, from = -1;  ///< parent ends: episode indices out, outcome lines in
  long current = -1;       ///< the episode it runs (-1: idle)
  std::string buf;
};

/// A pool of forked worker processes running the given episodes; `on_result` gets each
/// outcome as it comes, `idle` is called about every 100 ms (and after each result).
class Pool {
 public:
  /// `log_path`: the workers' stdout and stderr (the simulator's messages), appended.
  Pool(const cg::Campaign& c, std::uint64_t seed, std::string fw, std::string log_path)
      : c_(c), seed_(seed), fw_(std::move(fw)), log_(std::move(log_path)) {}

  void run(const std::vector<long>& todo, int jobs, const std::function<void(const cg::Outcome&)>& on_result,
           const std::function<void()>& idle) {
    std::deque<long> queue(todo.begin(), todo.end());
    std::vector<Worker> w;
    const int n = std::max(1, std::min<int>(jobs, static_cast<int>(todo.size())));
    for (int k = 0; k < n; ++k) w.push_back(spawn(w));
    auto feed = [&](Worker& x) {
      if (queue.empty()) {
        if (x.to >= 0) ::close(x.to);
        x.to = -1;
        return;
      }
      x.current = queue.front();
      queue.pop_front();
      const std::int64_t i = x.current;
      if (!write_all(x.to, reinterpret_cast<const char*>(&i), sizeof i)) x.current = -1;  // died: seen at EOF
    };
    for (Worker& x : w) feed(x);
    while (true) {
      std::vector<pollfd> fds;
      std::vector<std::size_t> who;
      for (std::size_t k = 0; k < w.size(); ++k)
        if (w[k].from >= 0) {
          fds.push_back({w[k].from, POLLIN, 0});
          who.push_back(k);
        }
      if (fds.empty()) break;
      const int pr = ::poll(fds.data(), fds.size(), 100);
      if (idle) idle();
      if (pr <= 0) continue;
      for (std::size_t f = 0; f < fds.size(); ++f) {
        if ((fds[f].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
        Worker& x = w[who[f]];
        char b[4096];
        const ssize_t r = ::read(x.from, b, sizeof b);
        if (r < 0 && errno == EINTR) continue;
        if (r > 0) {
          x.buf.append(b, static_cast<std::size_t>(r));
          std::size_t nl;
          while ((nl = x.buf.find('\n')) != std::string::npos) {
            cg::Outcome o;
            if (!cg::outcome_from_line(x.buf.substr(0, nl), o)) {
              o = cg::Outcome{};
              o.index = x.current;
              o.outcome = o.cls = "error";
              o.cause = "unreadable worker reply";
            }
            x.buf.erase(0, nl + 1);
            x.current = -1;
            on_result(o);
            feed(x);
          }
          continue;
        }
        // EOF: the worker ended (its input closed) or died mid-episode.
        ::close(x.from);
        x.from = -1;
        int status = 0;
        ::waitpid(x.pid, &status, 0);
        if (x.current >= 0) {
          cg::Outcome o;
          o.index = x.current;
          o.outcome = o.cls = "crashed";
          o.cause = WIFSIGNALED(status)
                        ? std::string("worker killed by signal ") + strsignal(WTERMSIG(status))
                        : "worker exited with status " + std::to_string(WEXITSTATUS(status));
          x.current = -1;
          on_result(o);
          if (x.to >= 0) ::close(x.to);
          x.to = -1;
          if (!queue.empty()) {
            x = spawn(w);
            feed(x);
          }
        }
      }
    }
  }

 private:
  Worker spawn(const std::vector<Worker>& others) {
    int down[2], up[2];
    if (::pipe(down) != 0 || ::pipe(up) != 0) {
      std::perror("stride-campaign: pipe");
      std::exit(5);
    }
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = ::fork();
    if (pid < 0) {
      std::perror("stride-campaign: fork");
      std::exit(5);
    }
    if (pid == 0) {
      // The worker: close every other worker's pipes (else they never see EOF).
      for (const Worker& o : others) {
        if (o.to >= 0) ::close(o.to);
        if (o.from >= 0) ::close(o.from);
      }
      ::close(down[1]);
      ::close(up[0]);
      if (!log_.empty()) {
        const int fd = ::open(log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
        if (fd >= 0) {
          ::dup2(fd, 1);
          ::dup2(fd, 2);
          ::close(fd);
        }
      }
      std::int64_t i = 0;
      while (read_all(down[0], reinterpret_cast<char*>(&i), sizeof i)) {
        const cg::Outcome o = run_episode(c_, seed_, static_cast<long>(i), fw_);
        const std::string line = cg::outcome_to_line(o) + "\n";
        if (!write_all(up[1], line.data(), line.size())) break;
      }
      std::_Exit(0);
    }
    ::close(down[0]);
    ::close(up[1]);
    Worker x;
    x.pid = pid;
    x.to = down[1];
    x.from = up[0];
    return x;
  }

  const cg::Campaign& c_;
  std::uint64_t seed_;
  std::string fw_;
  std::string log_;
};

std::string fmt_time(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char b[32];
  const long t = std::lround(s);
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  return b;
}

class Progress {
 public:
  Progress(std::string name, long total, bool quiet)
      : name_(std::move(name)),
        total_(total),
        quiet_(quiet),
        tty_(::isatty(2) != 0),
        t0_(std::chrono::steady_clock::now()) {}
  void add(const cg::Outcome& o) {
    ++done_;
    ok_ += o.success ? 1 : 0;
    show(done_ == total_);
  }
  void show(bool force) {
    if (quiet_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.5 : 10.0)) return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - t0_).count();
    const double per_min = el > 0 ? 60.0 * static_cast<double>(done_) / el : 0.0;
    const double eta =
        done_ > 0 ? el / static_cast<double>(done_) * static_cast<double>(total_ - done_) : NAN;
    const cg::Interval w = cg::wilson(ok_, done_);
    std::fprintf(
        stderr,
        "%sstride-campaign %s: %ld/%ld done, succeeded %ld (%.1f %%, 95 %% %.1f-%.1f), %.1f episodes/min, "
        "ETA %s%s",
        tty_ ? "\r" : "", name_.c_str(), done_, total_, ok_,
        done_ ? 100.0 * static_cast<double>(ok_) / static_cast<double>(done_) : 0.0, 100.0 * w.lo,
        100.0 * w.hi, per_min, fmt_time(eta).c_str(), tty_ ? "   " : "\n");
    if (tty_ && done_ == total_) std::fputc('\n', stderr);
    std::fflush(stderr);
  }
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  std::string name_;
  long total_, done_ = 0, ok_ = 0;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point t0_, last_{};
};

bool write_text(const std::string& path, const std::string& text, std::string* err) {
  std::ofstream o(path);
  o << text;
  if (!o) {
    *err = path + ": write failed";
    return false;
  }
  return true;
}

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

std::string shell_quote(const std::string& s) {
  if (s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+") ==
      std::string::npos)
    return s;
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "stride-campaign: success rates over many randomised, seeded episodes (firmware <-> CAN <-> "
      "simulated robot, lockstep); tools/campaign/README.md"};
  std::string path, out_dir, seeds = "tune", plant, fw_override;
  std::string planner;
  long episodes = -1, episode = -1;
  std::uint64_t seed = 0;
  int jobs = 0;
  bool quiet = false, no_plots = false, check = false, force_mpi = false;
  app.add_option("campaign", path, "campaign file (JSON; tools/campaigns/*.json)")->required();
  app.add_option("-n,--episodes", episodes, "number of episodes (default: the file's \"episodes\")")
      ->check(CLI::Range(1L, 100000000L));
  auto* seed_opt = app.add_option("--seed", seed, "campaign seed (overrides --seeds)");
  app.add_option("--seeds", seeds,
                 "which of the file's seeds: tune (default; tests and tuning) or report (figures "
                 "only, never tuned on)")
      ->check(CLI::IsMember({"tune", "report"}));
  app.add_option("-j,--jobs", jobs,
                 "worker processes on this machine (default: every core; 1 per rank under MPI)")
      ->check(CLI::Range(1, 4096));
  app.add_option("-o,--out", out_dir, "output folder (default <build>/campaigns/<name>)");
  app.add_option("--episode", episode,
                 "run this one episode alone: writes its scenario.json, summary.json, "
                 "trace.csv and outcome.json into the output folder")
      ->check(CLI::Range(0L, 100000000L));
  app.add_option("--plant", plant, "plant profile or file for every episode (replaces the campaign's)");
  app.add_option("-c,--config", fw_override, "firmware configuration (replaces the campaign's)");
  app.add_option("--planner", planner,
                 "walk mode's step planner for every episode (replaces the configuration's "
                 "walk.planner)")
      ->check(CLI::IsMember({"ics", "dcm"}));
  app.add_flag("--check", check,
               "parse the campaign and every episode's scenario, print episode 0's and exit");
  app.add_flag("--no-plots", no_plots, "do not run the plot script");
  app.add_flag("--mpi", force_mpi, "initialise MPI even when no launcher is seen");
  app.add_flag("-q,--quiet", quiet, "no progress line");
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGPIPE, SIG_IGN);  // a worker that died shows as EOF, not as a signal here

  int rank = 0, ranks = 1;
  bool mpi = false;
#ifdef STRIDE_CAMPAIGN_MPI
  if (force_mpi || launched_by_mpi()) {
    MPI_Init(&argc, &argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    mpi = true;
  }
  auto finish = [&](int code) {
    if (mpi) {
      if (code != 0) MPI_Abort(MPI_COMM_WORLD, code);
      MPI_Finalize();
    }
    return code;
  };
#else
  if (force_mpi || launched_by_mpi()) {
    std::fprintf(stderr,
                 "stride-campaign: built without MPI (libopenmpi-dev was not found at configure time); "
                 "refusing to run as one of several copies\n");
    return 2;
  }
  auto finish = [](int code) { return code; };
#endif
  (void)mpi;

  cg::Campaign c;
  std::string err;
  if (!cg::load_campaign(path, STRIDE_FW_DEFAULT_CONFIG, c, &err)) {
    std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
    return finish(2);
  }
  if (!fw_override.empty()) c.firmware_config = fw_override;
  c.planner = planner;
  c.plant_override = plant;
  std::string seed_kind = seeds;
  if (seed_opt->count() > 0)
    seed_kind = "explicit";
  else
    seed = seeds == "report" ? c.report_seed : c.tune_seed;
  if (seed_opt->count() > 0 && seed == c.report_seed) seed_kind = "report";
  if (seed_opt->count() > 0 && seed == c.tune_seed) seed_kind = "tune";
  const long n = episodes > 0 ? episodes : c.episodes;
  if (out_dir.empty())
    out_dir = std::string(STRIDE_BUILD_DIR) + "/campaigns/" + c.name +
              (episode >= 0 ? "/episode_" + std::to_string(episode) : "");

  // Every episode's scenario must parse on this simulator (e.g. a plant section it does not know).
  for (long k = 0; k < (episode >= 0 ? 1 : n); ++k) {
    cg::Episode ep;
    sh::Scenario sc;
    if (!cg::generate(c, seed, episode >= 0 ? episode : k, ep, &err) ||
        !cg::episode_scenario(c, ep, sc, &err)) {
      std::fprintf(stderr, "stride-campaign: %s: %s\n", path.c_str(), err.c_str());
      return finish(2);
    }
    if (check && k == 0 && rank == 0) std::printf("%s\n", ep.scenario.dump(2).c_str());
  }
  if (check) return finish(0);

  std::error_code ec;
  if (rank == 0) {
    std::filesystem::create_directories(out_dir, ec);
    if (ec) {
      std::fprintf(stderr, "stride-campaign: %s: %s\n", out_dir.c_str(), ec.message().c_str());
      return finish(4);
    }
  }
  // The firmware configuration (patched: a scratch copy per process; ranks may not share a disk).
  std::string fw;
  const std::string scratch = (std::filesystem::temp_directory_path() /
                               ("stride-campaign-" + std::to_string(::getpid()) + "-firmware.json"))
                                  .string();
  if (!cg::firmware_config_path(c, scratch, fw, &err)) {
    std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
    return finish(4);
  }
  {
    const stride::firmware::ConfigResult fc = stride::firmware::load_config(fw);
    if (!fc.config) {
      std::fprintf(stderr, "stride-campaign: %s\n", fc.error.message().c_str());
      return finish(4);
    }
    // the configuration's planner, named in the outputs
    if (c.planner.empty()) c.planner = stride::firmware::walk_planner_name(fc.config->walk.planner);
    g_tables = cg::campaign_tables(fw, &err);
    if (!g_tables) {
      std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
      return finish(4);
    }
  }
  struct Scratch {
    std::string p;
    ~Scratch() {
      if (!p.empty()) std::remove(p.c_str());
    }
  } scratch_guard{fw == scratch ? scratch : std::string()};

  if (episode >= 0) {
    // One episode alone: as in the campaign (the outcome row), then again with a full trace for the files.
    if (rank != 0) return finish(0);
    cg::Episode ep;
    if (!cg::generate(c, seed, episode, ep, &err)) {
      std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
      return finish(2);
    }
    const cg::Outcome o = run_episode(c, seed, episode, fw);
    ex::RunResult r;
    sh::Scenario sc;
    const cg::Outcome o_full = run_episode(c, seed, episode, fw, 1, &r, &sc);
    if (o.outcome == "error") {
      std::fprintf(stderr, "stride-campaign: episode %ld: %s\n", episode, o.cause.c_str());
      return finish(3);
    }
    ex::RunOptions opt;
    opt.firmware_config = fw;
    opt.stand = stand_of(c.stand);
    opt.planner = planner_of(c.planner);
    opt.trace_every = 1;
    if (!write_text(out_dir + "/scenario.json", ep.scenario.dump(2) + "\n", &err) ||
        !ex::write_outputs(out_dir, sc, opt, r, &err)) {
      std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
      return finish(4);
    }
    if (fw == scratch)
      std::filesystem::copy_file(scratch, out_dir + "/firmware.json",
                                 std::filesystem::copy_options::overwrite_existing, ec);
    json oj = json::parse(cg::outcome_to_line(o));
    oj["row"] = cg::episodes_csv(c, {ep}, {o});
    oj["full_trace_run_agrees"] =
        o_full.outcome == o.outcome && o_full.cls == o.cls && o_full.fall_time_s == o.fall_time_s;
    if (!write_text(out_dir + "/outcome.json", oj.dump(2) + "\n", &err)) {
      std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
      return finish(4);
    }
    std::printf("%s", cg::episodes_csv(c, {ep}, {o}).c_str());
    std::printf("episode %ld: %s%s%s -> %s (scenario.json, trace.csv, summary.json, outcome.json)\n", episode,
                (o.cls + (o.success ? " (success)" : " (failure)")).c_str(), o.cause.empty() ? "" : ": ",
                o.cause.c_str(), out_dir.c_str());
    if (o_full.outcome != o.outcome)
      std::fprintf(stderr, "stride-campaign: warning: the full-trace run gave %s, the campaign run %s\n",
                   o_full.outcome.c_str(), o.outcome.c_str());
    return finish(0);
  }

  // The episodes: all drawn here (cheap), run by this rank's workers, gathered on rank 0.
  std::vector<cg::Episode> eps(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k)
    if (!cg::generate(c, seed, k, eps[static_cast<std::size_t>(k)], &err)) {
      std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
      return finish(2);
    }
  if (jobs <= 0) {
    const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    jobs = ranks > 1 ? 1 : static_cast<int>(hw);
  }
  std::vector<long> mine;
  for (long k = rank; k < n; k += ranks) mine.push_back(k);
  std::vector<cg::Outcome> outs(static_cast<std::size_t>(n));
  std::vector<bool> have(static_cast<std::size_t>(n), false);
  Progress prog(c.name, n, quiet || rank != 0);
  auto take = [&](const cg::Outcome& o) {
    if (o.index < 0 || o.index >= n || have[static_cast<std::size_t>(o.index)]) return;
    outs[static_cast<std::size_t>(o.index)] = o;
    have[static_cast<std::size_t>(o.index)] = true;
    prog.add(o);
  };
  if (rank == 0 && !quiet)
    std::fprintf(stderr, "stride-campaign %s: %ld episodes, seed %llu (%s), %d job%s%s\n", c.name.c_str(), n,
                 static_cast<unsigned long long>(seed), seed_kind.c_str(), jobs, jobs == 1 ? "" : "s",
                 ranks > 1 ? (" on each of " + std::to_string(ranks) + " MPI ranks").c_str() : "");

  int ranks_done = 1;
  std::function<void()> idle;
  std::function<void(const cg::Outcome&)> on_result = take;
#ifdef STRIDE_CAMPAIGN_MPI
  constexpr int kTagResult = 1, kTagDone = 2;
  auto drain = [&](bool block) {
    while (ranks_done < ranks) {
      int flag = 0;
      MPI_Status st;
      // Polled, not MPI_Probe: OpenMPI's blocking probe spins a core while the other ranks work.
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) {
        if (!block) return;
        ::usleep(20000);
        continue;
      }
      int len = 0;
      MPI_Get_count(&st, MPI_CHAR, &len);
      std::string buf(static_cast<std::size_t>(len), '\0');
      MPI_Recv(buf.data(), len, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (st.MPI_TAG == kTagDone) {
        ++ranks_done;
        continue;
      }
      cg::Outcome o;
      if (cg::outcome_from_line(buf, o)) take(o);
    }
  };
  if (mpi && ranks > 1) {
    if (rank == 0) {
      idle = [&] { drain(false); };
    } else {
      on_result = [&](const cg::Outcome& o) {
        const std::string line = cg::outcome_to_line(o);
        MPI_Send(line.data(), static_cast<int>(line.size()), MPI_CHAR, 0, kTagResult, MPI_COMM_WORLD);
      };
    }
  }
#endif
  // Rank 0 logs into the output folder; other ranks (maybe on another disk) into their temp folder.
  const std::string log = rank == 0 ? out_dir + "/workers.log"
                                    : (std::filesystem::temp_directory_path() /
                                       ("stride-campaign-rank" + std::to_string(rank) + ".log"))
                                          .string();
  if (rank == 0) std::remove(log.c_str());
  Pool pool(c, seed, fw, log);
  if (!mine.empty()) pool.run(mine, jobs, on_result, idle);
#ifdef STRIDE_CAMPAIGN_MPI
  if (mpi && ranks > 1) {
    if (rank != 0) {
      MPI_Send(nullptr, 0, MPI_CHAR, 0, kTagDone, MPI_COMM_WORLD);
      MPI_Finalize();
      return 0;
    }
    drain(true);
  }
#endif
  (void)ranks_done;
  for (long k = 0; k < n; ++k)
    if (!have[static_cast<std::size_t>(k)]) {
      outs[static_cast<std::size_t>(k)].index = k;
      outs[static_cast<std::size_t>(k)].outcome = outs[static_cast<std::size_t>(k)].cls = "error";
      outs[static_cast<std::size_t>(k)].cause = "no result received";
    }

  cg::RunInfo info;
  info.seed = seed;
  info.seed_kind = seed_kind;
  info.jobs = jobs;
  info.ranks = ranks;
  info.wall_s = prog.elapsed();
  info.out_dir = out_dir;
#ifdef STRIDE_CAMPAIGN_MPI
  info.mpi_built = true;
#endif
  info.reproduce_prefix = shell_quote(argv[0]) + " " + shell_quote(path) +
                          (plant.empty() ? std::string() : " --plant " + shell_quote(plant)) +
                          (fw_override.empty() ? std::string() : " -c " + shell_quote(fw_override)) +
                          (planner.empty() ? std::string() : " --planner " + planner);
  json summ = cg::summary(c, eps, outs, info);
  summ["run"]["cwd"] = std::filesystem::current_path().string();
  if (!write_text(out_dir + "/episodes.csv", cg::episodes_csv(c, eps, outs), &err) ||
      !write_text(out_dir + "/summary.json", summ.dump(2) + "\n", &err)) {
    std::fprintf(stderr, "stride-campaign: %s\n", err.c_str());
    return finish(4);
  }
  const cg::Interval w = cg::wilson(summ["successes"].get<long>(), n);
  std::printf(
      "%s: %s %ld of %ld = %.1f %% (95 %% Wilson %.1f-%.1f %%), seed %llu (%s), %.0f s wall, %d job%s "
      "x %d "
      "rank%s -> %s\n",
      c.name.c_str(), c.success.kind == cg::SuccessRule::Kind::kNoFall ? "no fall in" : "succeeded (walking)",
      summ["successes"].get<long>(), n, 100.0 * summ["success_rate"].get<double>(), 100.0 * w.lo,
      100.0 * w.hi, static_cast<unsigned long long>(seed), seed_kind.c_str(), info.wall_s, jobs,
      jobs == 1 ? "" : "s", ranks, ranks == 1 ? "" : "s", out_dir.c_str());
  std::string classes;
  for (const auto& [k, v] : summ["outcome_classes"].items())
    if (v.get<long>() > 0) classes += (classes.empty() ? "" : ", ") + k + " " + std::to_string(v.get<long>());
  std::printf("  rule %s; classes: %s\n", summ["success_rule"]["what"].get<std::string>().c_str(),
              classes.c_str());
  for (const json& g : summ["failures_by_cause"])
    std::printf("  %4ld x %s\n", g["count"].get<long>(), g["cause"].get<std::string>().c_str());
  if (!no_plots && ::access("/usr/bin/python3", X_OK) == 0) {
    const std::string script = std::string(STRIDE_SOURCE_DIR) + "/tools/campaign/plot_campaign.py";
    std::vector<std::string> a = {"/usr/bin/python3", script, out_dir};
    std::vector<char*> av;
    for (std::string& s : a) av.push_back(s.data());
    av.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, av[0], nullptr, nullptr, av.data(), environ) == 0) {
      int st = 0;
      ::waitpid(pid, &st, 0);
      if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
        std::fprintf(stderr, "stride-campaign: the plot script failed\n");
    }
  }
  return finish(0);
}
