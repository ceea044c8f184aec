/**
 * @file bench_mls.cc
 * MLS shape functions (value and gradient) per second on irregular
 * particles (seed Eq. 31, beta_irr = 0.3) with a crack through the cloud:
 * support radius R = 4 spacings (about 50 neighbours: the horizon of
 * 4 spacings) and R = 8 spacings (about 200: the DSIF default of 2
 * horizons). One thread, so the number measures the per-point work.
 *
 *   build/bench/bench_mls --benchmark_repetitions=3 --benchmark_report_aggregates_only=false
 */
#include <peridsif/meshfree/mls.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>
#include <vector>

using namespace peridsif;
using namespace peridsif::meshfree;

namespace
{
  /// 120 x 120 particles of spacing 1 moved by up to 0.3 per coordinate.
  std::vector<Point2> irregular_particles()
  {
    std::mt19937                           generator(3);
    std::uniform_real_distribution<double> r(-0.3, 0.3);
    std::vector<Point2>                    particles;
    for (int j = 0; j < 120; ++j)
      for (int i = 0; i < 120; ++i)
        particles.push_back({i + 0.5 + r(generator), j + 0.5 + r(generator)});
    return particles;
  }

  /// 4096 points at random in the middle of the cloud (supports inside it).
  std::vector<Point2> evaluation_points()
  {
    std::mt19937                           generator(5);
    std::uniform_real_distribution<double> r(20., 100.);
    std::vector<Point2>                    points;
    for (int k = 0; k < 4096; ++k)
      points.push_back({r(generator), r(generator)});
    return points;
  }

  void mls_points(benchmark::State &state)
  {
    const tbb::global_control   one_thread(tbb::global_control::max_allowed_parallelism, 1);
    const std::vector<Point2>   particles = irregular_particles();
    const std::vector<Point2>   points    = evaluation_points();
    const std::vector<MlsCrack> cracks    = {{{Segment2{{-1., 60.3}, {60.2, 60.3}}}, {{60.2, 60.3}}}};
    MlsOptions                  options;
    options.support_radius = static_cast<double>(state.range(0));
    std::size_t entries    = 0;
    for (auto _ : state)
      {
        const ShapeFunctions sf = mls_shape_functions(particles, points, cracks, options);
        entries                 = sf.particle.size();
        benchmark::DoNotOptimize(sf.value.data());
      }
    state.counters["points/s"] =
      benchmark::Counter(static_cast<double>(points.size()), benchmark::Counter::kIsIterationInvariantRate);
    state.counters["neighbours"] = static_cast<double>(entries) / static_cast<double>(points.size());
  }
} // namespace

BENCHMARK(mls_points)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
