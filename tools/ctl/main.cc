// stride-ctl: sends one operator command to a running stride-firmware over its
// local control socket (Unix datagram) and prints the answer.
//   stride-ctl start | stop | stand | reset | estop | status | vdes 0.5
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "stride/firmware/control_socket.h"

int main(int argc, char** argv) {
  CLI::App app{"stride-ctl: operator commands for stride-firmware"};
  std::string socket = "/run/stride/ctl.sock";
  int timeout_ms = 1000;
  app.add_option("-s,--socket", socket, "the firmware's control socket (config key control_socket)");
  app.add_option("-t,--timeout-ms", timeout_ms, "how long to wait for the answer");
  app.require_subcommand(1);
  double v = 0.0;
  app.add_subcommand("start", "stand -> walk");
  app.add_subcommand("stop", "walk -> stand");
  app.add_subcommand("stand", "enable torque and stand once preflight passes (when auto_stand is off)");
  app.add_subcommand("reset", "leave safe stop (after the ramp) and run preflight again");
  app.add_subcommand("estop", "emergency stop: safe stop now, latched");
  app.add_subcommand("status", "print mode, trip reason, counters");
  auto* vdes = app.add_subcommand("vdes", "set the desired walking speed");
  vdes->add_option("speed_mps", v, "m/s")->required();
  CLI11_PARSE(app, argc, argv);

  const std::string name = app.get_subcommands().front()->get_name();
  std::string cmd = name;
  if (name == "vdes") cmd += " " + std::to_string(v);
  std::string reply;
  const bool ok = stride::firmware::send_command(socket, cmd, reply, timeout_ms);
  std::printf("%s\n", reply.c_str());
  return ok ? 0 : 1;
}
