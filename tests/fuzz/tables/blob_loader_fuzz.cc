// libFuzzer target for the policy-table blob loader (core/tables/blob.h): any byte
// string must be refused or yield a view whose every value can be read in bounds
// and is finite. Build: -DSTRIDE_WITH_FUZZ=ON with clang (tests/fuzz/README or
// tables/README.md); run: build-fuzz/bin/fuzz/tables_blob_loader_fuzz
// tests/fuzz/tables/corpus/tables_blob_loader_fuzz -max_total_time=60
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <initializer_list>

#include "stride/core/tables/blob.h"

namespace ct = stride::core::tables;

namespace {
constexpr std::size_t kMax = 1u << 20;
alignas(16) std::uint8_t g_buf[kMax];
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMax) size = kMax;
  std::memcpy(g_buf, data, size);
  // Exact-size heap copy as well, so that ASan sees reads past the end of the input.
  auto* exact = static_cast<std::uint8_t*>(std::malloc(size == 0 ? 1 : size));
  std::memcpy(exact, data, size);
  for (const std::uint8_t* p :
       {static_cast<const std::uint8_t*>(g_buf), static_cast<const std::uint8_t*>(exact)}) {
    ct::TableView v;
    ct::BlobInfo info;
    if (ct::load_any_table(p, size, &v, &info) == stride::core::Status::kOk) {
      const std::size_t n = v.num_points();
      for (int f = 0; f < v.num_fields; ++f) {
        for (std::size_t i = 0; i < n; ++i) {
          if (!std::isfinite(ct::field_value(v, f, i))) std::abort();
        }
      }
      if (std::strlen(info.name) >= ct::kBlobNameLen) std::abort();
    }
    ct::TableExpectation e;
    e.subsystem = ct::Subsystem::kSagittalSingle;
    e.rank = 4;
    e.check_axes = true;
    e.axes[0] = {-0.35f, 0.45f, 41};
    (void)ct::load_table(p, size, e, &v, &info);
  }
  std::free(exact);
  return 0;
}
