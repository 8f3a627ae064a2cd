#pragma once
/// @file
/// The world side of a plant (plant.h): the Simbody robot's body, its joint friction
/// and hard stops, its feet, the ground and the contact law, as a WorldConfig.
///
/// Every seeded quantity is drawn from its own stream of `seed` (a stream per
/// quantity, so changing one field does not reshuffle the others):
///   "body.mass", "body.com", "body.inertia": per segment in the order torso, left
///     thigh, left shank, right thigh, right shank (com: x, y, z per segment);
///   "body.leg_length": left thigh, left shank, right thigh, right shank;
///   "ground.rough": the rough patch's corner heights (GroundConfig::rough_seed).
/// The same plant and seed give the same WorldConfig, bit for bit.
///
/// Not RT code; the simulator is not on the robot.

#include <cstdint>

#include "stride/simhost/plant.h"
#include "stride/simhost/world.h"

namespace stride::simhost {

/// Fills the body, feet, ground, contact and joint parts of *out from p (the rest of
/// *out, step and IMU place, is left as it is). The ideal plant leaves a default
/// WorldConfig exactly as it is. Aborts with a message naming the field if
/// p.feet.model or p.ground.contact_law is not one of the known names.
void apply_plant_to_world(const Plant& p, std::uint64_t seed, WorldConfig* out);

/// A uniform draw in [-1, 1) of stream `name` of `seed` (index: the draw's number in
/// the stream): what apply_plant_to_world uses, for tests and tools.
double plant_uniform(std::uint64_t seed, const char* name, std::uint64_t index);

}  // namespace stride::simhost
