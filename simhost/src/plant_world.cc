#include "stride/simhost/plant_world.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace stride::simhost {

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::uint64_t fnv1a64(const char* s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (; *s != '\0'; ++s) h = (h ^ static_cast<unsigned char>(*s)) * 0x100000001b3ull;
  return h;
}

std::uint64_t stream_key(std::uint64_t seed, const char* name) {
  return splitmix64(seed ^ splitmix64(fnv1a64(name)));
}

// Draws of one stream, in order.
class Stream {
 public:
  Stream(std::uint64_t seed, const char* name) : key_(stream_key(seed, name)) {}
  double uniform_pm() {  // [-1, 1)
    const std::uint64_t h = splitmix64(key_ ^ splitmix64(index_++));
    return 2.0 * (double(h >> 11) * 0x1.0p-53) - 1.0;
  }

 private:
  std::uint64_t key_;
  std::uint64_t index_ = 0;
};

constexpr double kDeg = M_PI / 180.0;
// Height of the box whose inertia the rigid foot has (with the sole's length and width).
constexpr double kFootBoxHeight_m = 0.08;

[[noreturn]] void bad_field(const char* field, const std::string& value) {
  std::fprintf(stderr, "simhost: plant %s: unknown value \"%s\"\n", field, value.c_str());
  std::abort();
}

}  // namespace

double plant_uniform(std::uint64_t seed, const char* name, std::uint64_t index) {
  const std::uint64_t h = splitmix64(stream_key(seed, name) ^ splitmix64(index));
  return 2.0 * (double(h >> 11) * 0x1.0p-53) - 1.0;
}

void apply_plant_to_world(const Plant& p, std::uint64_t seed, WorldConfig* out) {
  WorldConfig& w = *out;

  // Body: per-segment errors, payload, leg lengths.
  const BodyPlant& b = p.body;
  SegmentConfig* segments[5] = {&w.body.torso, &w.body.thigh[0], &w.body.shank[0], &w.body.thigh[1],
                                &w.body.shank[1]};
  if (b.mass_error_max_frac > 0) {
    Stream s(seed, "body.mass");
    for (SegmentConfig* seg : segments) seg->mass_kg *= 1.0 + b.mass_error_max_frac * s.uniform_pm();
  }
  if (b.com_error_max_m > 0) {
    Stream s(seed, "body.com");
    for (SegmentConfig* seg : segments)
      for (double& c : seg->com_m) c += b.com_error_max_m * s.uniform_pm();
  }
  if (b.inertia_error_max_frac > 0) {
    Stream s(seed, "body.inertia");
    for (SegmentConfig* seg : segments) {
      const double f = 1.0 + b.inertia_error_max_frac * s.uniform_pm();  // one factor: stays a valid inertia
      for (double& i : seg->inertia_kgm2) i *= f;
    }
  }
  if (b.leg_length_error_max_m > 0) {
    Stream s(seed, "body.leg_length");
    for (int side = 0; side < 2; ++side) {
      w.body.thigh_length_m[side] += b.leg_length_error_max_m * s.uniform_pm();
      w.body.shank_length_m[side] += b.leg_length_error_max_m * s.uniform_pm();
    }
  }
  w.body.payload_kg = b.payload_kg;
  w.body.payload_p_T_m = b.payload_p_T_m;

  // Feet.
  if (p.feet.model == "point")
    w.feet.model = FootModel::kPoint;
  else if (p.feet.model == "rigid")
    w.feet.model = FootModel::kRigid;
  else
    bad_field("feet.model", p.feet.model);
  w.feet.sole_length_m = p.feet.sole_length_m;
  w.feet.sole_width_m = p.feet.sole_width_m;
  w.feet.foot_mass_kg = p.feet.foot_mass_kg;
  const double m = p.feet.foot_mass_kg, l = p.feet.sole_length_m, wd = p.feet.sole_width_m,
               h = kFootBoxHeight_m;
  w.feet.foot_inertia_kgm2 = {m * (wd * wd + h * h) / 12.0, m * (l * l + h * h) / 12.0,
                              m * (l * l + wd * wd) / 12.0};

  // Joints: friction and hard stops.
  w.joints.coulomb_Nm = p.actuators.coulomb_Nm;
  w.joints.viscous_Nms_per_rad = p.actuators.viscous_Nms_per_rad;
  w.joints.hard_stops = p.actuators.hard_stops;
  w.joints.hard_stop_stiffness_Nm_per_rad = p.actuators.hard_stop_stiffness_Nm_per_rad;
  w.joints.hard_stop_damping_Nms_per_rad = p.actuators.hard_stop_damping_Nms_per_rad;

  // Ground and contact law.
  const GroundPlant& g = p.ground;
  w.contact.mu = g.mu;
  w.contact.k_normal_Npm = g.stiffness_Npm;
  w.contact.b_normal_Nspm = g.damping_Nspm;
  if (g.contact_law == "damped")
    w.contact.law = ContactLaw::kDamped;
  else if (g.contact_law == "bouncy")
    w.contact.law = ContactLaw::kBouncy;
  else
    bad_field("ground.contact_law", g.contact_law);
  w.contact.restitution = g.restitution;
  w.ground.slope_pitch_rad = g.slope_pitch_deg * kDeg;
  w.ground.slope_roll_rad = g.slope_roll_deg * kDeg;
  w.ground.boxes.clear();
  for (const GroundBox& box : g.boxes)
    w.ground.boxes.push_back({box.center_xy_m, box.size_xy_m, box.height_m});
  w.ground.rough_amplitude_m = g.rough_amplitude_m;
  w.ground.rough_cell_m = g.rough_cell_m;
  w.ground.rough_x_min_m = g.rough_x_min_m;
  w.ground.rough_x_max_m = g.rough_x_max_m;
  w.ground.rough_seed = stream_key(seed, "ground.rough");

  // A robot whose legs or ground differ from the nominal is put down on its feet.
  w.fit_feet_on_reset = b.leg_length_error_max_m > 0 || g.slope_pitch_deg != 0 || g.slope_roll_deg != 0 ||
                        !g.boxes.empty() || g.rough_amplitude_m > 0;
}

}  // namespace stride::simhost
