// detect() must not touch the heap in steady state (constant image size). The test binary
// interposes the glibc allocation entry points (malloc & co., which operator new and
// OpenCV's fastMalloc end in) and counts calls while a flag is set.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>

#include "synthetic.h"
#include "thin_wire_vo/core/edges/edge_detector.h"

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define TWV_COUNT_ALLOCS 1
extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
}
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocs{0};
inline void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocs.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace
extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t s) {
  count();
  return __libc_calloc(n, s);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  void* p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif

namespace twv {
namespace {

TEST(EdgeDetectorAlloc, NoHeapAllocationInSteadyState) {
#ifndef TWV_COUNT_ALLOCS
  GTEST_SKIP() << "allocation counting needs glibc";
#else
  using namespace synth_test;
  const cv::Mat a = toGray8(texture(752, 480, 30, 200, 3), 2.0, 1);
  const cv::Mat b = toGray8(texture(752, 480, 30, 200, 4) * 0.8, 2.0, 2);
  EdgeDetector det;
  EdgeMap map;
  // Warm-up: buffers grow to the largest frame seen.
  for (int i = 0; i < 8; ++i) det.detect(i % 2 ? a : b, map);
  g_allocs = 0;
  g_counting = true;
  for (int i = 0; i < 6; ++i) det.detect(i % 2 ? a : b, map);
  g_counting = false;
  EXPECT_EQ(g_allocs.load(), 0) << "heap allocations in 6 steady-state frames";
  EXPECT_GT(map.points.size(), 1000u);
  // Sanity check that the counter works.
  g_counting = true;
  std::vector<int>* v = new std::vector<int>(100);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocs.load(), 2);
#endif
}

}  // namespace
}  // namespace twv
