#pragma once
/// @file
/// The local control socket: a Unix datagram socket served by a non-RT thread.
/// Each datagram is one command (commands.h); the thread parses it, pushes it
/// into the SPSC queue the RT thread polls (the e-stop also sets an atomic
/// flag first, so it is seen even if the queue were full) and answers the
/// sender with one line. "status" is answered from the seqlocked snapshot.
/// The thread polls with a timeout and reads with MSG_DONTWAIT; it shares no
/// lock with the RT thread.
///
/// Nothing here is RT-safe; none of it runs on the RT thread.

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "stride/firmware/commands.h"
#include "stride/firmware/spsc_ring.h"

namespace stride::firmware {

class ControlServer {
 public:
  ControlServer(SpscRing<Command>& queue, std::atomic<bool>& estop, const SeqLock<StatusSnapshot>& status)
      : queue_(queue), estop_(estop), status_(status) {}
  ~ControlServer() { stop(); }
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  /// Binds `path` (a filesystem path; a leading '@' means the Linux abstract
  /// namespace) and starts the thread. Returns false with the reason in err.
  bool start(const std::string& path, std::string& err);
  void stop();
  [[nodiscard]] std::uint64_t received() const noexcept { return received_.load(); }

 private:
  void run();
  SpscRing<Command>& queue_;
  std::atomic<bool>& estop_;
  const SeqLock<StatusSnapshot>& status_;
  int fd_ = -1;
  std::string path_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> received_{0};
};

/// Formats a status snapshot as one line ("ok mode=stand ..."). Not RT-safe.
std::string format_status(const StatusSnapshot& s);

/// Client side (stride-ctl, tests): sends one command and waits up to
/// timeout_ms for the answer. Returns false with the reason in `reply`.
bool send_command(const std::string& socket_path, const std::string& command, std::string& reply,
                  int timeout_ms = 1000);

}  // namespace stride::firmware
