#pragma once
/**
 * @file sif_pair.h
 * A pair of stress intensity factors (mode I and mode II).
 */

namespace peridsif::fracture
{
  /// Mode-I and mode-II stress intensity factors (Pa sqrt(m)), in the
  /// crack-tip frame of THEORY.md sec. 2: K_II > 0 when sigma'_12 > 0 ahead of
  /// the tip.
  struct SifPair
  {
    double K_I  = 0.;
    double K_II = 0.;
  };
} // namespace peridsif::fracture
