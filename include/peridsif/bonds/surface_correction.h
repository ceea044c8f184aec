#pragma once
/**
 * @file surface_correction.h
 * The volume correction of the peridynamic surface (skin) effect, after Le &
 * Bobaru (Comput. Mech. 2018): a particle near a free surface or a crack face
 * has a truncated family; each bond's weight is scaled by
 *
 *   lambda_ij = 2 V0 / (V_H(x_i) + V_H(x_j)),
 *
 * V_H(x_i) = sum_j V_j beta_j the volume of the actual (truncated, cut)
 * family of particle i and V0 its value for a complete interior family. The
 * factor is symmetric, so the bond forces stay pairwise balanced.
 *
 * Apply it to the BondList BEFORE building an ospd::ForceEvaluator (which
 * computes the weighted volumes m from the weights at construction). With
 * the OSPD kernels, whose dilatation and force are normalised by the actual
 * weighted volume m_i of each particle, the correction only re-weights the
 * bonds of a family relative to each other (an interior particle with
 * neighbours near a surface weights those bonds up).
 */
#include <peridsif/bonds/bond_list.h>

#include <vector>

namespace peridsif::bonds
{
  /**
   * Family volumes V_H(x_i) = sum_j V_j beta_j over the bonds of each
   * particle (cut bonds are absent, so crack faces count as surfaces), with
   * beta_j = partial_volume(|xi|, delta, d) when @p options.partial_volumes,
   * else 1.
   * @param[in] bonds the bond list
   * @param[in] positions interleaved reference positions (m)
   * @param[in] volumes particle volumes (m^2)
   * @param[in] options the horizon, spacing and partial-volume switch the
   *   bonds were built with
   * @return one value per particle (m^2)
   */
  std::vector<double> family_volumes(const BondList            &bonds,
                                     const std::vector<double> &positions,
                                     const std::vector<double> &volumes,
                                     const BondOptions         &options);

  /**
   * V0: the family volume of an interior particle of the square lattice of
   * spacing d (the seeder's regular arrangement), d^2 sum_{(k,l) != 0}
   * beta(d |(k,l)|) (the particle itself is not in its family). For
   * delta = 4d with partial volumes it is 49.42 d^2: with the particle's own
   * cell, pi delta^2 to 0.3 %. For an irregular arrangement of the same d it
   * approximates the mean interior value.
   * @throws peridsif::Error unless horizon > 0 and spacing > 0
   */
  double lattice_family_volume(const BondOptions &options);

  /**
   * Scale every bond's weight (its stored c / |xi|^2, in float) by
   * lambda_ij = 2 V0 / (V_H(i) + V_H(j)). The
   * corrected families no longer use the lattice stencil of the kernels
   * (every particle becomes a general one).
   * @param[in,out] bonds the bond list
   * @param[in] family_volume V_H per particle, from family_volumes()
   * @param[in] interior_family_volume V0 (m^2), > 0
   * @throws peridsif::Error on a size mismatch or V0 <= 0
   */
  void apply_volume_correction(BondList                  &bonds,
                               const std::vector<double> &family_volume,
                               double                     interior_family_volume);
} // namespace peridsif::bonds
