#pragma once
// The firmware tests' fake robot: the firmware library's FakeNodes adapter.
#include "stride/firmware/fake_nodes.h"

namespace stride::test {
using FakeRobot = stride::firmware::fake::FakeNodes;
}  // namespace stride::test
