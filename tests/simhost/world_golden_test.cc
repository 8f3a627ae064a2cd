// The world with a default configuration (and with the ideal plant applied) follows,
// bit for bit, a trajectory recorded with the simulator before the plant existed
// (tests/simhost/data/world_golden.bin). STRIDE_WRITE_WORLD_GOLDEN=<file> rewrites it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "stride/core/model/robot_indices.h"
#include "stride/simhost/plant_world.h"
#include "stride/simhost/world.h"
#include "stride/tables/constants.h"
#include "world_golden_run.h"

namespace stride::simhost {
namespace {

std::vector<double> read_golden(const char* path) {
  std::vector<double> v;
  std::FILE* f = std::fopen(path, "rb");
  if (f == nullptr) return v;
  double x = 0;
  while (std::fread(&x, sizeof x, 1, f) == 1) v.push_back(x);
  std::fclose(f);
  return v;
}

void expect_bitwise(const std::vector<double>& got, const std::vector<double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_EQ(std::memcmp(&got[i], &want[i], sizeof(double)), 0)
        << "record value " << i << ": " << got[i] << " vs golden " << want[i];
}

TEST(WorldGolden, DefaultConfigIsTodaysTrajectory) {
  World w;
  const std::vector<double> rec = golden_run(w);
  if (const char* out = std::getenv("STRIDE_WRITE_WORLD_GOLDEN")) {
    std::FILE* f = std::fopen(out, "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(rec.data(), sizeof(double), rec.size(), f);
    std::fclose(f);
  }
  const std::vector<double> want = read_golden(STRIDE_WORLD_GOLDEN);
  ASSERT_FALSE(want.empty()) << STRIDE_WORLD_GOLDEN;
  expect_bitwise(rec, want);
}

TEST(WorldGolden, IdealPlantIsTodaysTrajectory) {
  WorldConfig c;
  apply_plant_to_world(Plant{}, 12345, &c);
  World w(c);
  expect_bitwise(golden_run(w), read_golden(STRIDE_WORLD_GOLDEN));
}

}  // namespace
}  // namespace stride::simhost
