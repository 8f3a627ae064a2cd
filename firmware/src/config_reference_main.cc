// stride-config-reference: prints the firmware configuration reference (markdown)
// from the loader's declaration tables; firmware/README.md carries it between the
// config-reference markers (tests/firmware/config_test.cc compares the two).
#include <cstdio>

#include "stride/firmware/config.h"

int main() {
  std::fputs(stride::firmware::config_reference_markdown().c_str(), stdout);
  return 0;
}
