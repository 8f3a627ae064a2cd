#include "stride/firmware/control_socket.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "stride/core/supervisor/supervisor.h"

namespace stride::firmware {

namespace {

bool make_addr(const std::string& path, sockaddr_un& a, socklen_t& len, std::string& err) {
  std::memset(&a, 0, sizeof a);
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(a.sun_path)) {
    err = "control socket path empty or too long: " + path;
    return false;
  }
  std::memcpy(a.sun_path, path.data(), path.size());
  if (path[0] == '@') a.sun_path[0] = '\0';  // abstract namespace
  len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size());
  return true;
}

}  // namespace

std::string format_status(const StatusSnapshot& s) {
  namespace sv = stride::core::supervisor;
  std::ostringstream o;
  o << "ok mode=" << to_string(s.mode) << " cycle=" << s.cycle
    << " t_s=" << static_cast<double>(s.t_ns) * 1e-9 << " v_des=" << s.v_des_mps
    << " torque=" << (s.torque_enabled ? "on" : "off") << " overruns=" << s.overruns
    << " log_dropped=" << s.log_dropped << " rx=" << s.rx_frames << " rx_rejected=" << s.rx_rejected
    << " rt=" << (s.degraded_rt ? "degraded" : "ok");
  if (s.trip_reason != 0)
    o << " trip=\"" << sv::to_string(static_cast<sv::Reason>(s.trip_reason))
      << "\" trip_index=" << int(s.trip_index) << " trip_value=" << s.trip_value
      << " trip_cycle=" << s.trip_cycle << " ramp=" << s.safe_stop_scale;
  if (s.mode == Mode::kPreflight && s.preflight_reason != 0)
    o << " preflight=\"" << sv::to_string(static_cast<sv::Reason>(s.preflight_reason))
      << "\" preflight_index=" << int(s.preflight_index);
  return o.str();
}

bool ControlServer::start(const std::string& path, std::string& err) {
  sockaddr_un a;
  socklen_t len;
  if (!make_addr(path, a, len, err)) return false;
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    err = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  if (path[0] != '@') ::unlink(path.c_str());
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), len) != 0) {
    err = "bind " + path + ": " + std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    return false;
  }
  path_ = path;
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
  return true;
}

void ControlServer::stop() {
  if (thread_.joinable()) {
    stop_.store(true);
    thread_.join();
  }
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
    if (!path_.empty() && path_[0] != '@') ::unlink(path_.c_str());
  }
}

void ControlServer::run() {
  static std::atomic<std::uint64_t> seq{0};
  char buf[256];
  while (!stop_.load()) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    sockaddr_un from;
    socklen_t from_len = sizeof from;
    const ssize_t n =
        ::recvfrom(fd_, buf, sizeof buf - 1, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) continue;
    buf[n] = '\0';
    received_.fetch_add(1);
    std::string reply;
    std::size_t len = static_cast<std::size_t>(n);
    while (len > 0 && (buf[len - 1] == '\n' || buf[len - 1] == ' ')) --len;
    if (len == 6 && std::strncmp(buf, "status", 6) == 0) {
      reply = format_status(status_.read());
    } else {
      Command c;
      const char* why = "";
      if (!parse_command(buf, len, c, &why)) {
        reply = std::string("error ") + why;
      } else {
        c.seq = ++seq;
        if (c.kind == CommandKind::kEStop) estop_.store(true);  // seen next cycle even if the queue is full
        if (queue_.push(c) || c.kind == CommandKind::kEStop)
          reply = "ok queued " + std::string(buf, len);
        else
          reply = "error command queue full";
      }
    }
    if (from_len > offsetof(sockaddr_un, sun_path))
      (void)::sendto(fd_, reply.data(), reply.size(), MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from),
                     from_len);
  }
}

bool send_command(const std::string& socket_path, const std::string& command, std::string& reply,
                  int timeout_ms) {
  sockaddr_un to;
  socklen_t to_len;
  if (!make_addr(socket_path, to, to_len, reply)) return false;
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    reply = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  // Bind an abstract address so the firmware can answer (autobind: empty name).
  sockaddr_un self;
  std::memset(&self, 0, sizeof self);
  self.sun_family = AF_UNIX;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&self), sizeof(sa_family_t)) != 0) {
    reply = std::string("bind: ") + std::strerror(errno);
    ::close(fd);
    return false;
  }
  if (::sendto(fd, command.data(), command.size(), 0, reinterpret_cast<sockaddr*>(&to), to_len) < 0) {
    reply = "cannot reach the firmware at " + socket_path + ": " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) {
    reply = "no answer from the firmware within " + std::to_string(timeout_ms) + " ms";
    ::close(fd);
    return false;
  }
  char buf[1024];
  const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
  ::close(fd);
  if (n < 0) {
    reply = std::string("recv: ") + std::strerror(errno);
    return false;
  }
  reply.assign(buf, static_cast<std::size_t>(n));
  return reply.rfind("ok", 0) == 0;
}

}  // namespace stride::firmware
