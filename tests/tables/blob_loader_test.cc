// The blob loader refuses every kind of bad blob with a clear status, never reads
// out of bounds (run under ASan in CI), allocates nothing, and int16 quantisation
// stays within its stated bound.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "alloc_guard.h"
#include "stride/core/tables/blob.h"
#include "stride/dp/blob_writer.h"

namespace ct = stride::core::tables;
using stride::core::Status;
using stride::dp::OwnedTable;

namespace {

OwnedTable small_table(std::uint32_t seed = 1) {
  OwnedTable t;
  t.name = "test_table";
  t.subsystem = ct::Subsystem::kSagittalDouble;
  t.v_des_mps = 0.56f;
  t.spec_hash = 0x1234abcd5678ef00ull;
  t.axes = {{-0.35, 0.45, 5}, {-0.6, 1.8, 7}, {0.0, 0.2, 3}};
  t.allocate(2);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.0f, 20.0f);
  for (auto& f : t.fields)
    for (auto& x : f) x = u(rng);
  return t;
}

// A copy in 16-byte aligned storage, as embedded blobs are.
struct Aligned {
  explicit Aligned(const std::vector<std::uint8_t>& b) : buf((b.size() + 15) / 16 + 1) {
    if (!b.empty()) std::memcpy(data(), b.data(), b.size());
    size = b.size();
  }
  std::uint8_t* data() { return reinterpret_cast<std::uint8_t*>(buf.data()); }
  std::vector<std::max_align_t> buf;
  std::size_t size = 0;
};

ct::BlobHeader* header(Aligned& a) { return reinterpret_cast<ct::BlobHeader*>(a.data()); }

void reseal(Aligned& a) {  // recompute both CRCs after a deliberate edit
  ct::BlobHeader* h = header(a);
  h->payload_crc32 = ct::crc32(a.data() + sizeof(ct::BlobHeader), h->payload_bytes);
  h->header_crc32 = ct::crc32(h, offsetof(ct::BlobHeader, header_crc32));
}

Status load(Aligned& a, std::size_t size) {
  ct::TableView v;
  return ct::load_any_table(a.data(), size, &v);
}

}  // namespace

TEST(BlobLoader, Crc32KnownAnswer) {
  EXPECT_EQ(ct::crc32("123456789", 9), 0xCBF43926u);  // the standard check value
  EXPECT_EQ(ct::crc32("", 0), 0u);
}

TEST(BlobLoader, RoundTripFloat32IsExact) {
  const OwnedTable t = small_table();
  Aligned a(stride::dp::encode_blob(t, {ct::Quant::kFloat32}));
  ct::TableView v;
  ct::BlobInfo info;
  ASSERT_EQ(ct::load_any_table(a.data(), a.size, &v, &info), Status::kOk);
  EXPECT_EQ(v.subsystem, ct::Subsystem::kSagittalDouble);
  EXPECT_EQ(v.rank, 3);
  EXPECT_EQ(v.num_fields, 2);
  EXPECT_FLOAT_EQ(v.v_des_mps, 0.56f);
  EXPECT_EQ(info.spec_hash, t.spec_hash);
  EXPECT_STREQ(info.name, "test_table");
  EXPECT_EQ(v.num_points(), t.num_points());
  for (int f = 0; f < 2; ++f)
    for (std::size_t i = 0; i < t.num_points(); ++i) ASSERT_EQ(ct::field_value(v, f, i), t.fields[f][i]);
}

TEST(BlobLoader, Int16QuantisationErrorIsBounded) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const OwnedTable t = small_table(seed);
    Aligned a(stride::dp::encode_blob(t));
    ct::TableView v;
    ASSERT_EQ(ct::load_any_table(a.data(), a.size, &v), Status::kOk);
    for (int f = 0; f < 2; ++f) {
      ASSERT_EQ(v.fields[f].quant, ct::Quant::kInt16);
      const double bound = stride::dp::int16_error_bound(t, f);
      // 23 units of range over 65534 steps: half a step is ~1.8e-4.
      EXPECT_LT(bound, 2.0e-4);
      double worst = 0.0;
      for (std::size_t i = 0; i < t.num_points(); ++i) {
        worst = std::max(worst, std::fabs(static_cast<double>(ct::field_value(v, f, i)) - t.fields[f][i]));
      }
      EXPECT_LE(worst, bound) << "field " << f;
      EXPECT_GT(worst, 0.1 * bound) << "the bound should be tight, not vacuous";
    }
  }
}

TEST(BlobLoader, ConstantFieldRoundTrips) {
  OwnedTable t = small_table();
  std::fill(t.fields[1].begin(), t.fields[1].end(), 7.25f);
  Aligned a(stride::dp::encode_blob(t));
  ct::TableView v;
  ASSERT_EQ(ct::load_any_table(a.data(), a.size, &v), Status::kOk);
  EXPECT_NEAR(ct::field_value(v, 1, 3), 7.25f, 1e-5);
}

TEST(BlobLoader, RefusesBadBlobs) {
  const auto good = stride::dp::encode_blob(small_table());
  {
    Aligned a(good);
    header(a)->magic[0] = 'X';
    EXPECT_EQ(load(a, a.size), Status::kBadMagic);
  }
  {
    Aligned a(good);
    header(a)->version = 2;
    EXPECT_EQ(load(a, a.size), Status::kBadVersion);
  }
  {
    Aligned a(good);
    header(a)->version = 2;
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kBadVersion);
  }
  {
    Aligned a(good);
    a.data()[sizeof(ct::BlobHeader) + 5] ^= 0x01;  // one payload bit
    EXPECT_EQ(load(a, a.size), Status::kBadChecksum);
  }
  {
    Aligned a(good);
    header(a)->axes[1].n = 8;  // header bit flip without resealing
    EXPECT_EQ(load(a, a.size), Status::kBadChecksum);
  }
  {
    Aligned a(good);
    header(a)->axes[1].n = 8;  // resealed: the sizes disagree
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kBadSize);
  }
  {
    Aligned a(good);
    EXPECT_EQ(load(a, a.size - 1), Status::kBadSize);
    EXPECT_EQ(load(a, 10), Status::kBadSize);
    EXPECT_EQ(load(a, 0), Status::kBadSize);
  }
  {
    Aligned a(good);
    header(a)->fields[0].scale = NAN;
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kNonFinite);
  }
  {
    Aligned a(good);
    header(a)->axes[0].max = INFINITY;
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kNonFinite);
  }
  {
    Aligned a(good);
    header(a)->axes[0].max = header(a)->axes[0].min;  // empty range
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kBadAxes);
  }
  {
    Aligned a(good);
    header(a)->fields[1].data_offset = header(a)->fields[0].data_offset;  // overlapping fields
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kBadSize);
  }
  {
    Aligned a(good);
    header(a)->name[ct::kBlobNameLen - 1] = 'x';
    std::memset(header(a)->name, 'x', ct::kBlobNameLen);  // no terminator
    reseal(a);
    EXPECT_EQ(load(a, a.size), Status::kBadSize);
  }
  {
    ct::TableView v;
    EXPECT_EQ(ct::load_any_table(nullptr, 100, &v), Status::kInvalidArgument);
    Aligned a(good);
    EXPECT_EQ(ct::load_any_table(a.data() + 1, a.size - 1, &v), Status::kInvalidArgument);  // misaligned
    EXPECT_EQ(ct::load_any_table(a.data(), a.size, nullptr), Status::kInvalidArgument);
  }
}

TEST(BlobLoader, RefusesNonFiniteFloat32Values) {
  OwnedTable t = small_table();
  Aligned a(stride::dp::encode_blob(t, {ct::Quant::kFloat32}));
  ct::BlobHeader* h = header(a);
  const float nan = NAN;
  std::memcpy(a.data() + sizeof(ct::BlobHeader) + h->fields[1].data_offset + 4 * 3, &nan, 4);
  reseal(a);
  EXPECT_EQ(load(a, a.size), Status::kNonFinite);
}

TEST(BlobLoader, ChecksWhatTheConsumerExpects) {
  const OwnedTable t = small_table();
  Aligned a(stride::dp::encode_blob(t));
  ct::TableView v;
  ct::TableExpectation e;
  e.subsystem = ct::Subsystem::kSagittalDouble;
  e.rank = 3;
  e.min_fields = 2;
  e.check_axes = true;
  e.axes[0] = {-0.35f, 0.45f, 5};
  e.axes[1] = {-0.6f, 1.8f, 7};
  e.axes[2] = {0.0f, 0.2f, 3};
  EXPECT_EQ(ct::load_table(a.data(), a.size, e, &v), Status::kOk);
  auto bad = e;
  bad.subsystem = ct::Subsystem::kCoronalDouble;
  EXPECT_EQ(ct::load_table(a.data(), a.size, bad, &v), Status::kBadAxes);
  EXPECT_EQ(v.rank, 0) << "a refused blob leaves the view empty";
  bad = e;
  bad.rank = 4;
  EXPECT_EQ(ct::load_table(a.data(), a.size, bad, &v), Status::kBadAxes);
  bad = e;
  bad.axes[1].n = 49;
  EXPECT_EQ(ct::load_table(a.data(), a.size, bad, &v), Status::kBadAxes);
  bad = e;
  bad.axes[0].max = 0.5f;
  EXPECT_EQ(ct::load_table(a.data(), a.size, bad, &v), Status::kBadAxes);
  bad = e;
  bad.min_fields = 3;
  EXPECT_EQ(ct::load_table(a.data(), a.size, bad, &v), Status::kBadAxes);
}

TEST(BlobLoader, EveryTruncationAndByteFlipIsRefusedWithoutCrashing) {
  const auto good = stride::dp::encode_blob(small_table());
  // Every prefix: the loader must refuse and never read past the given size (ASan checks).
  for (std::size_t n = 0; n < good.size(); ++n) {
    std::vector<std::uint8_t> prefix(good.begin(), good.begin() + static_cast<long>(n));
    Aligned a(prefix);
    ASSERT_NE(load(a, n), Status::kOk) << n;
  }
  // Every single-byte change of the header and the first payload bytes is detected.
  for (std::size_t i = 0; i < sizeof(ct::BlobHeader) + 64; ++i) {
    Aligned a(good);
    a.data()[i] ^= 0x5A;
    ASSERT_NE(load(a, a.size), Status::kOk) << "byte " << i;
  }
}

TEST(BlobLoader, AllocatesNothing) {
  Aligned a(stride::dp::encode_blob(small_table()));
  ct::TableView v;
  ct::BlobInfo info;
  stride::test::AllocGuard guard;
  Status s = Status::kFault;
  for (int i = 0; i < 100; ++i) s = ct::load_any_table(a.data(), a.size, &v, &info);
  const auto allocs = guard.allocations();
  EXPECT_EQ(s, Status::kOk);
  EXPECT_EQ(allocs, 0u);
}
