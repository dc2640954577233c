// Latencies of the instructions on the disc sweep's chain (docs/benchmarks.md,
// "The sweep as one kernel call per lane"): each benchmark runs one dependent
// chain, so its time per item is one instruction's latency. BM_ChainAdd (an
// integer add: one cycle) gives the clock: cycles = time / BM_ChainAdd's time.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <cstring>

namespace {
using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));
constexpr int kChain = 4096;  // dependent instructions per iteration

// Keeps x in a register and opaque to the compiler (no folding of the chain).
template <class T>
inline void opaque(T& x) {
  asm volatile("" : "+x"(x));
}
// The chain's result, without taking x's address (which would keep x in
// memory through the chain).
inline void keep(v8f x) {
  float first = x[0];
  benchmark::DoNotOptimize(first);
}
inline void keep(std::uint64_t x) { benchmark::DoNotOptimize(x); }

void BM_ChainAdd(benchmark::State& st) {
  std::uint64_t x = 1;
  for (auto _ : st)
    for (int i = 0; i < kChain; ++i) asm volatile("add $1, %0" : "+r"(x));
  keep(x);
  st.SetItemsProcessed(st.iterations() * kChain);
}
BENCHMARK(BM_ChainAdd);

void BM_ChainMax(benchmark::State& st) {
  v8f x = {1, 2, 3, 4, 5, 6, 7, 8};
  const v8f y = {0.5f, 0, 0, 0, 0, 0, 0, 0};
  for (auto _ : st)
    for (int i = 0; i < kChain; ++i) {
      x = __builtin_ia32_maxps256(x, y);
      opaque(x);
    }
  keep(x);
  st.SetItemsProcessed(st.iterations() * kChain);
}
BENCHMARK(BM_ChainMax);

// Lane j takes lane j + 1 of (x, y): the sweep's shift across two vectors.
void BM_ChainShuffle(benchmark::State& st) {
  v8f x = {1, 2, 3, 4, 5, 6, 7, 8};
  const v8f y = x;
  constexpr v8i kShift = {1, 2, 3, 4, 5, 6, 7, 8};
  for (auto _ : st)
    for (int i = 0; i < kChain; ++i) {
      x = __builtin_shuffle(x, y, kShift);
      opaque(x);
    }
  keep(x);
  st.SetItemsProcessed(st.iterations() * kChain);
}
BENCHMARK(BM_ChainShuffle);

#if defined(__AVX512F__)
// The same shift across two 16-float registers (the sweep's rows of 9 to 16
// columns where AVX-512 has them).
using v16f = float __attribute__((vector_size(64)));
using v16i = std::int32_t __attribute__((vector_size(64)));
void BM_ChainShuffle16(benchmark::State& st) {
  v16f x = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  const v16f y = x;
  constexpr v16i kShift = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  for (auto _ : st)
    for (int i = 0; i < kChain; ++i) {
      x = __builtin_shuffle(x, y, kShift);
      asm volatile("" : "+v"(x));
    }
  float first = x[0];
  benchmark::DoNotOptimize(first);
  st.SetItemsProcessed(st.iterations() * kChain);
}
BENCHMARK(BM_ChainShuffle16);
#endif

// A store and a load of the same 8 floats (arg 0), or a load that spans
// two stores (arg 1: one float further on).
void BM_ChainStoreLoad(benchmark::State& st) {
  alignas(64) float buf[32] = {};
  const int offset = static_cast<int>(st.range(0));
  v8f x = {1, 2, 3, 4, 5, 6, 7, 8};
  for (auto _ : st)
    for (int i = 0; i < kChain; ++i) {
      std::memcpy(buf, &x, sizeof x);
      std::memcpy(buf + 8, &x, sizeof x);
      std::memcpy(&x, buf + offset, sizeof x);
      opaque(x);
    }
  keep(x);
  st.SetItemsProcessed(st.iterations() * kChain);
}
BENCHMARK(BM_ChainStoreLoad)->Arg(0)->Arg(1);
}  // namespace
