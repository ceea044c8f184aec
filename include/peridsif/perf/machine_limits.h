#pragma once
/**
 * @file machine_limits.h
 * The physical limits a bond loop runs against, measured on the machine at
 * hand (peridsif benchmark prints its rates as fractions of them): the
 * memory bandwidth of a STREAM triad and the peak of fused multiply-adds on
 * the widest vectors the build targets. Both are measured, not looked up:
 * the machines this runs on are shared and their clocks vary.
 */
#include <cstddef>

namespace peridsif::perf
{
  /// Bytes per second of a[i] = b[i] + s c[i] over arrays far larger than
  /// the caches (24 bytes per element, STREAM's count), on @p threads
  /// threads, best of @p repeats.
  double stream_triad_bandwidth(unsigned int threads, std::size_t n_elements = std::size_t(1) << 24,
                                unsigned int repeats = 5);

  /// Floating-point operations per second (a multiply-add counts 2) of
  /// independent fused multiply-add chains on 8 double lanes, on
  /// @p threads threads, best of @p repeats.
  double peak_flops(unsigned int threads, unsigned int repeats = 5);
} // namespace peridsif::perf
