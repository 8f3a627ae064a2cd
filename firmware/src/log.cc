#include "stride/firmware/log.h"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>

namespace stride::firmware {

std::string format_record(const LogRecord& r) {
  std::ostringstream s;
  s.precision(9);
  const double t_s = static_cast<double>(r.t_ns) * 1e-9;
  if (r.kind == LogKind::kCycle) {
    s << "C " << r.cycle << ' ' << t_s << ' ' << static_cast<int>(r.mode) << ' ';
    s.precision(6);
    s << r.wake_latency_ns * 1e-3 << ' ' << r.compute_ns * 1e-3 << ' ' << r.v_des_mps << ' ' << r.scale;
    for (float v : r.q_rad) s << ' ' << v;
    for (float v : r.qd_radps) s << ' ' << v;
    for (float v : r.tau_cmd_Nm) s << ' ' << v;
  } else {
    static const char* const kNames[] = {"cycle",     "mode",    "trip",           "command",
                                         "preflight", "overrun", "controlled-stop"};
    s << "E " << r.cycle << ' ' << t_s << ' ' << kNames[static_cast<int>(r.kind)] << ' '
      << static_cast<int>(r.a) << ' ' << static_cast<int>(r.b) << ' ' << r.value;
  }
  return s.str();
}

bool Logger::start(const std::string& path, std::string& err) {
  if (!path.empty()) {
    file_ = std::fopen(path.c_str(), "w");
    if (file_ == nullptr) {
      err = path + ": " + std::strerror(errno);
      return false;
    }
    std::fputs(
        "# stride-firmware log: C cycle t_s mode wake_us compute_us v_des scale q[12] qd[12] tau_cmd[12]; "
        "E cycle t_s event a b value\n",
        file_);
  }
  stop_.store(false);
  thread_ = std::thread([this] { run(); });
  return true;
}

void Logger::run() {
  LogRecord r;
  for (;;) {
    bool any = false;
    while (ring_.pop(r)) {
      any = true;
      if (file_ != nullptr) {
        const std::string line = format_record(r);
        std::fwrite(line.data(), 1, line.size(), file_);
        std::fputc('\n', file_);
      }
      written_.fetch_add(1, std::memory_order_relaxed);
    }
    if (!any) {
      if (stop_.load(std::memory_order_acquire)) {
        if (ring_.pop(r)) {  // pushed between the last pop and the stop flag: write it too
          if (file_ != nullptr) {
            const std::string line = format_record(r);
            std::fwrite(line.data(), 1, line.size(), file_);
            std::fputc('\n', file_);
          }
          written_.fetch_add(1, std::memory_order_relaxed);
          continue;
        }
        break;
      }
      if (file_ != nullptr) std::fflush(file_);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
}

void Logger::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_release);
  thread_.join();
  if (file_ != nullptr) {
    std::fprintf(file_, "# dropped %llu written %llu\n", static_cast<unsigned long long>(dropped()),
                 static_cast<unsigned long long>(written()));
    std::fclose(file_);
    file_ = nullptr;
  }
}

}  // namespace stride::firmware
