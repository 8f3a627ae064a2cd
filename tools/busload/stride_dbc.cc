// stride-dbc: writes the DBC file of the Stride protocol (from protocol_signals.h).
//   stride-dbc [OUT]     (default: stdout)
#include <cstdio>
#include <fstream>

#include "stride/drivers/protocol_signals.h"

int main(int argc, char** argv) {
  const std::string dbc = stride::drivers::proto::generate_dbc();
  if (argc < 2) {
    std::fwrite(dbc.data(), 1, dbc.size(), stdout);
    return 0;
  }
  std::ofstream out(argv[1], std::ios::binary);
  out << dbc;
  return out ? 0 : 1;
}
