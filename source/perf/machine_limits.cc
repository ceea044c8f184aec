#include <peridsif/perf/machine_limits.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

namespace peridsif::perf
{
  namespace
  {
    double seconds_since(const std::chrono::steady_clock::time_point start)
    {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
  } // namespace

  double stream_triad_bandwidth(const unsigned int threads, const std::size_t n,
                                const unsigned int repeats)
  {
    std::unique_ptr<double[]> a(new double[n]), b(new double[n]), c(new double[n]);
    const double              s = 0.5;
    double                    best = 1e300;
    tbb::task_arena(static_cast<int>(threads)).execute([&] {
      // one chunk per thread, the same chunks in every pass (first touch
      // included), as STREAM's static schedule
      const std::size_t chunk = (n + threads - 1) / threads;
      const auto        each  = [&](auto &&body) {
        tbb::parallel_for(0u, threads, [&](const unsigned int t) {
          const std::size_t begin = std::min(n, t * chunk), end = std::min(n, begin + chunk);
          body(begin, end);
        });
      };
      each([&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i)
          {
            a[i] = 0.;
            b[i] = 1.;
            c[i] = 2.;
          }
      });
      for (unsigned int r = 0; r < repeats + 1; ++r)
        {
          const auto start = std::chrono::steady_clock::now();
          each([&](std::size_t begin, std::size_t end) {
            double *__restrict pa       = a.get();
            const double *__restrict pb = b.get();
            const double *__restrict pc = c.get();
            for (std::size_t i = begin; i < end; ++i)
              pa[i] = pb[i] + s * pc[i];
          });
          if (r > 0) // the first pass warms up
            best = std::min(best, seconds_since(start));
        }
    });
    // the result is read, so the passes cannot be dropped
    volatile double sink = a[n / 2];
    (void)sink;
    return 24. * double(n) / best;
  }

  double peak_flops(const unsigned int threads, const unsigned int repeats)
  {
    typedef double      Lanes __attribute__((vector_size(64)));
    constexpr int       chains = 16; // enough independent chains to cover the latency
    constexpr long      n_iterations = 1 << 22;
    std::vector<double> sums(threads);
    double              best = 1e300;
    tbb::task_arena(static_cast<int>(threads)).execute([&] {
      for (unsigned int r = 0; r < repeats + 1; ++r)
        {
          const auto start = std::chrono::steady_clock::now();
          tbb::parallel_for(0u, threads, [&](const unsigned int t) {
            Lanes acc[chains];
            for (int k = 0; k < chains; ++k)
              acc[k] = Lanes{} + (1. + 1e-3 * (k + t));
            const Lanes m = Lanes{} + (1. - 1e-12), add = Lanes{} + 1e-12;
            for (long i = 0; i < n_iterations; ++i)
              for (int k = 0; k < chains; ++k)
                acc[k] = acc[k] * m + add;
            double s = 0.;
            for (int k = 0; k < chains; ++k)
              for (int l = 0; l < 8; ++l)
                s += acc[k][l];
            sums[t] = s;
          });
          if (r > 0)
            best = std::min(best, seconds_since(start));
        }
    });
    volatile double sink = sums[0];
    (void)sink;
    return 2. * 8. * chains * double(n_iterations) * threads / best;
  }
} // namespace peridsif::perf
