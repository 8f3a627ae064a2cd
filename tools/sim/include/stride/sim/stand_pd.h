#pragma once
/// @file
/// A simple standing controller that sees only what the CAN master measured: joint
/// PD about a bent-knee standing pose, plus foot roll/pitch torques from the IMU tilt
/// (the robot has no ankles: the feet's CoP shift is what keeps it up). It is the
/// stand-in for the firmware's cycle in the in-process harness, simhost's tests and benchmarks, not the
/// product's controller (that is core/lowlevel + firmware/). RT-safe: no heap.

#include <array>
#include <span>

#include "stride/firmware/robot_io.h"

namespace stride::sim {

struct StandPdGains {
  double knee_rad = 0.3;  ///< standing knee bend (hips pitch by -knee/2)
  double kp_Nmprad = 800.0,
         kd_Nmsprad = 15.0;  ///< hip x/y, knee (kd 40 oscillates with the 1-period CAN delay)
  double kp_yaw_Nmprad = 30.0, kd_yaw_Nmsprad = 1.0;  ///< hip z (small inertia)
  double kd_tilt_Nmsprad = 30.0;                      ///< total foot roll torque per torso roll rate
  double k_com_y = 2.0;  ///< total foot roll torque per m g per m of CoM offset (coronal)
  double d_com_y = 0.4;  ///< ... per m g per m/s
  double k_com_x = 2.0;  ///< total foot pitch torque per m g per m of CoM offset over the feet
  double d_com_x = 0.4;  ///< ... per m g per m/s of CoM velocity
};

/// Returns the 12 actuator torques (robot_indices.h order) for one cycle.
std::array<double, 12> stand_pd(const firmware::Measurements& m, const StandPdGains& g = {});

}  // namespace stride::sim
