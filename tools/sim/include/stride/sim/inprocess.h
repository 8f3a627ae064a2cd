#pragma once
/// @file
/// The in-process lockstep harness: simhost's session (the Simbody robot and its
/// emulated nodes) and the firmware's CAN master in one process over in-process buses,
/// one control period per SYNC. It joins the two sides of the bus, so it lives in
/// tools/ (DESIGN.md section 2: simhost depends on core and drivers only). Not RT code.

#include <array>
#include <functional>
#include <string>

#include "stride/drivers/bus_map.h"
#include "stride/firmware/robot_io.h"
#include "stride/simhost/scenario.h"
#include "stride/simhost/session.h"

namespace stride::sim {

using simhost::Scenario;
using simhost::SessionOptions;
using simhost::Summary;

/// A per-cycle controller for the in-process lockstep runner: measurements -> 12 torques
/// (actuator order).
using Controller = std::function<std::array<double, 12>(const firmware::Measurements&, double t_s)>;

/// Lockstep, in one process: an InProcessHub per bus, the firmware's CAN master
/// (firmware::CanRobotIo, the one the robot runs; identity calibration) driven by
/// `controller` (default: stand_pd), the session; runs the scenario and returns the
/// summary. No supervisor: drive faults and timeouts are the drives' own. Operator
/// commands: start -> drive configuration, NMT start and torque enable; stop -> torque
/// off, drives damping; v_des is logged (the PD stand-in does not walk).
/// `summary_json`, if given, receives SimSession::summary_json().
Summary run_lockstep_in_process(const Scenario& scenario, const SessionOptions& options,
                                Controller controller = {},
                                const drivers::BusMap& map = drivers::default_bus_map(),
                                std::string* summary_json = nullptr);

}  // namespace stride::sim
