// Global allocation hooks behind stride::test::AllocGuard. See alloc_guard.h.
//
// Without sanitizers: malloc/calloc/realloc/free/aligned_alloc/posix_memalign/
// memalign are interposed in the executable and forward to glibc's __libc_*
// entry points; operator new/delete forward to malloc/free. Under ASan the
// sanitizer owns malloc, so instead we use its documented hook
// __sanitizer_install_malloc_and_free_hooks (compiler-rt
// include/sanitizer/allocator_interface.h).

#include "alloc_guard.h"

#include <cerrno>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define STRIDE_ALLOC_GUARD_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define STRIDE_ALLOC_GUARD_SANITIZER 1
#endif
#endif

namespace {
// initial-exec TLS: no allocation on first access (dynamic TLS would malloc).
__attribute__((tls_model("initial-exec"))) thread_local int t_armed = 0;
__attribute__((tls_model("initial-exec"))) thread_local std::uint64_t t_allocs = 0;
__attribute__((tls_model("initial-exec"))) thread_local std::uint64_t t_frees = 0;

inline void note_alloc() noexcept {
  if (t_armed) ++t_allocs;
}
inline void note_free() noexcept {
  if (t_armed) ++t_frees;
}
}  // namespace

#ifdef STRIDE_ALLOC_GUARD_SANITIZER
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void san_malloc_hook(const volatile void*, std::size_t) { note_alloc(); }
void san_free_hook(const volatile void*) { note_free(); }
const bool g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(san_malloc_hook, san_free_hook) != 0;
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  note_alloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  note_alloc();
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  note_alloc();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) note_free();
  __libc_free(p);
}
void* memalign(std::size_t a, std::size_t n) {
  note_alloc();
  return __libc_memalign(a, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  note_alloc();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  note_alloc();
  void* p = __libc_memalign(a, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
}  // extern "C"
namespace {
const bool g_hooks_installed = true;
}  // namespace
#endif

// operator new/delete: forward to malloc/free, which are counted above (directly,
// or through the sanitizer hooks).
void* operator new(std::size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return std::malloc(n ? n : 1); }
void* operator new(std::size_t n, std::align_val_t a) {
  void* p = nullptr;
  if (posix_memalign(
          &p, static_cast<std::size_t>(a) < sizeof(void*) ? sizeof(void*) : static_cast<std::size_t>(a),
          n ? n : 1) != 0)
    throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace stride::test {

AllocGuard::AllocGuard() noexcept : alloc_start_(t_allocs), free_start_(t_frees) { ++t_armed; }
AllocGuard::~AllocGuard() { --t_armed; }
std::uint64_t AllocGuard::allocations() const noexcept { return t_allocs - alloc_start_; }
std::uint64_t AllocGuard::frees() const noexcept { return t_frees - free_start_; }
bool alloc_hooks_active() noexcept { return g_hooks_installed; }

}  // namespace stride::test
