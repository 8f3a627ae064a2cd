#pragma once
// The firmware tests' fake robot: the FakeNodes test double (stride_firmware_testing).
#include "stride/firmware/testing/fake_nodes.h"

namespace stride::test {
using FakeRobot = stride::firmware::fake::FakeNodes;
}  // namespace stride::test
