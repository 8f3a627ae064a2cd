// SocketCanBus: Linux CAN_RAW sockets (see socketcan_bus.h).
#include "stride/drivers/socketcan_bus.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/netlink.h>
#include <linux/can/raw.h>
#include <linux/netlink.h>
#include <linux/rtnetlink.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace stride::drivers {
namespace {

std::int64_t mono_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

constexpr std::size_t kCmsgSpace = CMSG_SPACE(sizeof(std::uint32_t)) + CMSG_SPACE(sizeof(timespec));

}  // namespace

struct SocketCanBus::Impl {
  int sock = -1;
  int ifindex = 0;
  std::string ifname;
  SocketCanOptions opt;
  BusCounters c{};
  BusStatus st{};
  std::uint32_t last_ovfl = 0;
  std::int64_t bus_off_t_ns = 0;
  std::uint32_t restarts_done = 0;
  std::uint64_t restart_failures = 0;
  // Preallocated batch buffers.
  std::array<canfd_frame, kBatch> frames{};
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msgs{};
  std::array<std::array<char, kCmsgSpace>, kBatch> cmsg{};

  ~Impl() {
    if (sock >= 0) close(sock);
  }

  void set_state(BusState s, std::uint16_t& ev) noexcept {
    if (s == st.state) return;
    if (s == BusState::kBusOff) {
      ++c.bus_off_events;
      bus_off_t_ns = mono_ns();
      ev |= kEventBusOff;
    }
    if (s == BusState::kErrorPassive) {
      ++c.error_passive_events;
      ev |= kEventErrorPassive;
    }
    st.state = s;
  }

  void on_error_frame(const canfd_frame& f, std::uint16_t& ev) noexcept {
    ++c.error_frames;
    ev |= kEventErrorFrame;
    const canid_t cls = f.can_id & CAN_ERR_MASK;
    if ((cls & CAN_ERR_CNT) != 0 || (cls & CAN_ERR_CRTL) != 0) {
      st.tx_error_count = f.data[6];
      st.rx_error_count = f.data[7];
    }
    if ((cls & CAN_ERR_BUSOFF) != 0) {
      set_state(BusState::kBusOff, ev);
      return;
    }
    if ((cls & CAN_ERR_RESTARTED) != 0) {
      if (st.state == BusState::kBusOff) ++c.restarts;
      set_state(BusState::kErrorActive, ev);
      ev |= kEventRestarted;
    }
    if ((cls & CAN_ERR_CRTL) != 0) {
      const std::uint8_t d1 = f.data[1];
      if ((d1 & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0)
        set_state(BusState::kErrorPassive, ev);
      else if ((d1 & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0)
        set_state(BusState::kErrorWarning, ev);
#ifdef CAN_ERR_CRTL_ACTIVE
      else if ((d1 & CAN_ERR_CRTL_ACTIVE) != 0)
        set_state(BusState::kErrorActive, ev);
#endif
      if ((d1 & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0) {
        ++c.rx_overflow;
        ev |= kEventRxOverflow;
      }
    }
  }

  /// Sends RTM_NEWLINK with IFLA_CAN_RESTART (the `ip link set canX type can restart`).
  bool netlink_restart() noexcept {
    const int nl = socket(AF_NETLINK, SOCK_RAW | SOCK_CLOEXEC, NETLINK_ROUTE);
    if (nl < 0) return false;
    struct {
      nlmsghdr nh;
      ifinfomsg ifi;
      char attrbuf[128];
    } req{};
    req.nh.nlmsg_len = NLMSG_LENGTH(sizeof(ifinfomsg));
    req.nh.nlmsg_type = RTM_NEWLINK;
    req.nh.nlmsg_flags = NLM_F_REQUEST | NLM_F_ACK;
    req.nh.nlmsg_seq = 1;
    req.ifi.ifi_family = AF_UNSPEC;
    req.ifi.ifi_index = ifindex;
    auto add_attr = [&](rtattr* parent, unsigned short type, const void* data, int len) -> rtattr* {
      rtattr* a = reinterpret_cast<rtattr*>(reinterpret_cast<char*>(&req) + NLMSG_ALIGN(req.nh.nlmsg_len));
      a->rta_type = type;
      a->rta_len = static_cast<unsigned short>(RTA_LENGTH(len));
      if (len > 0) std::memcpy(RTA_DATA(a), data, static_cast<std::size_t>(len));
      req.nh.nlmsg_len = NLMSG_ALIGN(req.nh.nlmsg_len) + RTA_ALIGN(a->rta_len);
      (void)parent;
      return a;
    };
    rtattr* linkinfo = add_attr(nullptr, IFLA_LINKINFO, nullptr, 0);
    add_attr(linkinfo, IFLA_INFO_KIND, "can", 3);
    rtattr* data = add_attr(linkinfo, IFLA_INFO_DATA, nullptr, 0);
    const std::uint32_t one = 1;
    add_attr(data, IFLA_CAN_RESTART, &one, sizeof one);
    char* base = reinterpret_cast<char*>(&req);
    data->rta_len = static_cast<unsigned short>(base + req.nh.nlmsg_len - reinterpret_cast<char*>(data));
    linkinfo->rta_len =
        static_cast<unsigned short>(base + req.nh.nlmsg_len - reinterpret_cast<char*>(linkinfo));
    sockaddr_nl sa{};
    sa.nl_family = AF_NETLINK;
    bool ok = sendto(nl, &req, req.nh.nlmsg_len, 0, reinterpret_cast<sockaddr*>(&sa), sizeof sa) >= 0;
    if (ok) {
      char buf[256];
      pollfd p{nl, POLLIN, 0};
      ok = false;
      if (poll(&p, 1, 100) == 1) {
        const ssize_t n = recv(nl, buf, sizeof buf, 0);
        if (n >= static_cast<ssize_t>(NLMSG_LENGTH(sizeof(nlmsgerr)))) {
          const auto* nh = reinterpret_cast<const nlmsghdr*>(buf);
          if (nh->nlmsg_type == NLMSG_ERROR)
            ok = reinterpret_cast<const nlmsgerr*>(NLMSG_DATA(nh))->error == 0;
        }
      }
    }
    close(nl);
    return ok;
  }
};

bool SocketCanBus::available(std::string* why) {
  const int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s < 0) {
    if (why) *why = std::string("socket(AF_CAN, SOCK_RAW, CAN_RAW): ") + std::strerror(errno);
    return false;
  }
  close(s);
  return true;
}

std::unique_ptr<SocketCanBus> SocketCanBus::open(const std::string& ifname, const SocketCanOptions& opt,
                                                 std::string* error) {
  auto fail = [&](const std::string& what) -> std::unique_ptr<SocketCanBus> {
    if (error) *error = ifname + ": " + what + ": " + std::strerror(errno);
    return nullptr;
  };
  auto impl = std::make_unique<Impl>();
  impl->ifname = ifname;
  impl->opt = opt;
  impl->sock = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (impl->sock < 0) return fail("socket(AF_CAN)");
  ifreq ifr{};
  if (ifname.size() >= sizeof ifr.ifr_name) {
    errno = ENAMETOOLONG;
    return fail("interface name");
  }
  std::strncpy(ifr.ifr_name, ifname.c_str(), sizeof ifr.ifr_name - 1);
  if (ioctl(impl->sock, SIOCGIFINDEX, &ifr) < 0) return fail("SIOCGIFINDEX");
  impl->ifindex = ifr.ifr_ifindex;
  const int on = 1, off = 0;
  if (opt.fd && setsockopt(impl->sock, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0)
    return fail("CAN_RAW_FD_FRAMES");
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  if (setsockopt(impl->sock, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
    return fail("CAN_RAW_ERR_FILTER");
  if (setsockopt(impl->sock, SOL_CAN_RAW, CAN_RAW_LOOPBACK, opt.loopback ? &on : &off, sizeof on) < 0)
    return fail("CAN_RAW_LOOPBACK");
  if (setsockopt(impl->sock, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, opt.receive_own ? &on : &off, sizeof on) < 0)
    return fail("CAN_RAW_RECV_OWN_MSGS");
  if (setsockopt(impl->sock, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) return fail("SO_RXQ_OVFL");
  if (setsockopt(impl->sock, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) return fail("SO_TIMESTAMPNS");
  if (opt.rcvbuf_bytes > 0 &&
      setsockopt(impl->sock, SOL_SOCKET, SO_RCVBUF, &opt.rcvbuf_bytes, sizeof opt.rcvbuf_bytes) < 0)
    return fail("SO_RCVBUF");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = impl->ifindex;
  if (bind(impl->sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return fail("bind");
  for (std::size_t i = 0; i < kBatch; ++i) {
    impl->iov[i].iov_base = &impl->frames[i];
    impl->iov[i].iov_len = sizeof(canfd_frame);
  }
  impl->st.state = BusState::kErrorActive;
  impl->st.fd_enabled = opt.fd;
  return std::unique_ptr<SocketCanBus>(new SocketCanBus(std::move(impl)));
}

SocketCanBus::SocketCanBus(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SocketCanBus::~SocketCanBus() = default;

IoResult SocketCanBus::read(std::span<CanFrame> out) noexcept {
  Impl& m = *impl_;
  IoResult r;
  poll_restart();
  while (r.count < out.size()) {
    const std::size_t want = std::min<std::size_t>(kBatch, out.size() - r.count);
    for (std::size_t i = 0; i < want; ++i) {
      msghdr& h = m.msgs[i].msg_hdr;
      h = msghdr{};
      h.msg_iov = &m.iov[i];
      h.msg_iovlen = 1;
      h.msg_control = m.cmsg[i].data();
      h.msg_controllen = m.cmsg[i].size();
      m.iov[i].iov_len = sizeof(canfd_frame);
    }
    const int n = recvmmsg(m.sock, m.msgs.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
    if (n <= 0) {
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        r.status = Status::kFault;
        m.st.state = BusState::kDown;
      }
      break;
    }
    for (int i = 0; i < n; ++i) {
      const canfd_frame& k = m.frames[static_cast<std::size_t>(i)];
      msghdr& h = m.msgs[static_cast<std::size_t>(i)].msg_hdr;
      std::int64_t t_ns = 0;
      for (cmsghdr* cm = CMSG_FIRSTHDR(&h); cm != nullptr; cm = CMSG_NXTHDR(&h, cm)) {
        if (cm->cmsg_level == SOL_SOCKET && cm->cmsg_type == SO_RXQ_OVFL) {
          std::uint32_t ovfl = 0;
          std::memcpy(&ovfl, CMSG_DATA(cm), sizeof ovfl);
          if (ovfl != m.last_ovfl) {
            m.c.rx_overflow += static_cast<std::uint32_t>(ovfl - m.last_ovfl);
            m.last_ovfl = ovfl;
            r.events |= kEventRxOverflow;
          }
        } else if (cm->cmsg_level == SOL_SOCKET && cm->cmsg_type == SO_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(cm), sizeof ts);
          t_ns = static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
        }
      }
      if ((k.can_id & CAN_ERR_FLAG) != 0) {
        m.on_error_frame(k, r.events);
        continue;
      }
      const bool fd = m.msgs[static_cast<std::size_t>(i)].msg_len == CANFD_MTU;
      CanFrame& f = out[r.count++];
      f.flags = 0;
      if ((k.can_id & CAN_EFF_FLAG) != 0) f.flags |= kFlagExtended;
      if ((k.can_id & CAN_RTR_FLAG) != 0) f.flags |= kFlagRtr;
      if (fd) {
        f.flags |= kFlagFd;
        if ((k.flags & CANFD_BRS) != 0) f.flags |= kFlagBrs;
      }
      f.id = k.can_id & ((k.can_id & CAN_EFF_FLAG) != 0 ? CAN_EFF_MASK : CAN_SFF_MASK);
      f.len = k.len > (fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) ? (fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) : k.len;
      f.reserved0 = f.reserved1 = 0;
      f.t_rx_ns = t_ns != 0 ? t_ns : mono_ns();
      std::memcpy(f.data.data(), k.data, f.len);
    }
    if (static_cast<std::size_t>(n) < want) break;
  }
  m.c.rx_frames += r.count;
  if (m.st.state == BusState::kBusOff && r.status == Status::kOk) r.status = Status::kFault;
  return r;
}

IoResult SocketCanBus::write(std::span<const CanFrame> frames) noexcept {
  Impl& m = *impl_;
  IoResult r;
  if (m.st.state == BusState::kBusOff) {
    m.c.tx_dropped += frames.size();
    r.status = Status::kFault;
    return r;
  }
  std::size_t done = 0;
  while (done < frames.size()) {
    const std::size_t want = std::min<std::size_t>(kBatch, frames.size() - done);
    std::size_t prepared = 0;
    for (; prepared < want; ++prepared) {
      const CanFrame& f = frames[done + prepared];
      const bool fd = f.fd();
      if (!valid_len(f.len, fd) || (fd && !m.opt.fd) ||
          (f.extended() ? f.id > CAN_EFF_MASK : f.id > CAN_SFF_MASK) || f.error() || (fd && f.rtr())) {
        r.status = Status::kInvalidArgument;
        break;
      }
      canfd_frame& k = m.frames[prepared];
      std::memset(&k, 0, sizeof k);
      k.can_id = f.id | (f.extended() ? CAN_EFF_FLAG : 0u) | (f.rtr() ? CAN_RTR_FLAG : 0u);
      k.len = f.len;
      if (fd && (f.flags & kFlagBrs) != 0) k.flags = CANFD_BRS;
      std::memcpy(k.data, f.data.data(), f.len);
      m.iov[prepared].iov_len = fd ? CANFD_MTU : CAN_MTU;
      msghdr& h = m.msgs[prepared].msg_hdr;
      h = msghdr{};
      h.msg_iov = &m.iov[prepared];
      h.msg_iovlen = 1;
    }
    if (prepared == 0) break;
    const int n = sendmmsg(m.sock, m.msgs.data(), static_cast<unsigned>(prepared), MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == ENOBUFS || errno == EWOULDBLOCK) {
        r.events |= kEventTxFull;
      } else {
        r.status = Status::kFault;
      }
      break;
    }
    done += static_cast<std::size_t>(n);
    if (static_cast<std::size_t>(n) < prepared) {
      r.events |= kEventTxFull;
      break;
    }
    if (r.status != Status::kOk) break;
  }
  r.count = static_cast<std::uint32_t>(done);
  m.c.tx_frames += done;
  m.c.tx_dropped += frames.size() - done;
  return r;
}

BusStatus SocketCanBus::status() const noexcept { return impl_->st; }
BusCounters SocketCanBus::counters() const noexcept { return impl_->c; }

Status SocketCanBus::set_filters(std::span<const CanFilter> filters) noexcept {
  if (filters.size() > kMaxFilters) return Status::kInvalidArgument;
  std::array<can_filter, kMaxFilters> k{};
  for (std::size_t i = 0; i < filters.size(); ++i) {
    const CanFilter& f = filters[i];
    k[i].can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u);
    k[i].can_mask = (f.mask & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK)) | CAN_EFF_FLAG | CAN_RTR_FLAG;
  }
  // An empty set means "pass everything" (the kernel's default filter).
  if (filters.empty()) {
    can_filter all{0, 0};
    return setsockopt(impl_->sock, SOL_CAN_RAW, CAN_RAW_FILTER, &all, sizeof all) == 0 ? Status::kOk
                                                                                       : Status::kFault;
  }
  return setsockopt(impl_->sock, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(),
                    static_cast<socklen_t>(filters.size() * sizeof(can_filter))) == 0
             ? Status::kOk
             : Status::kFault;
}

void SocketCanBus::set_restart_policy(const RestartPolicy& policy) noexcept { impl_->opt.restart = policy; }

void SocketCanBus::poll_restart() noexcept {
  Impl& m = *impl_;
  if (m.st.state != BusState::kBusOff || m.st.restart_latched) return;
  const RestartPolicy& p = m.opt.restart;
  if (p.mode != RestartPolicy::Mode::kAuto) return;
  if (mono_ns() < m.bus_off_t_ns + static_cast<std::int64_t>(p.delay_ms) * 1000000LL) return;
  if (p.max_restarts != 0 && m.restarts_done >= p.max_restarts) {
    m.st.restart_latched = true;
    return;
  }
  ++m.restarts_done;
  m.bus_off_t_ns = mono_ns();  // next attempt after another delay
  if (m.netlink_restart()) {
    // The kernel reports CAN_ERR_RESTARTED; until then assume error-active.
    ++m.c.restarts;
    m.st.state = BusState::kErrorActive;
  } else {
    ++m.restart_failures;
  }
}

Status SocketCanBus::restart() noexcept {
  Impl& m = *impl_;
  m.st.restart_latched = false;
  m.restarts_done = 0;
  if (m.st.state != BusState::kBusOff) return Status::kOk;
  if (!m.netlink_restart()) {
    ++m.restart_failures;
    return Status::kFault;
  }
  ++m.c.restarts;
  m.st.state = BusState::kErrorActive;
  return Status::kOk;
}

bool SocketCanBus::wait_readable(std::int64_t timeout_ns) noexcept {
  pollfd p{impl_->sock, POLLIN, 0};
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(timeout_ns % 1000000000LL);
  return ppoll(&p, 1, &ts, nullptr) == 1;
}

const char* SocketCanBus::name() const noexcept { return impl_->ifname.c_str(); }
int SocketCanBus::fd() const noexcept { return impl_->sock; }
std::uint64_t SocketCanBus::restart_failures() const noexcept { return impl_->restart_failures; }

}  // namespace stride::drivers
