#pragma once
/**
 * @file particle_set.h
 * The particles of a 2D plate, stored as a structure of arrays: one
 * contiguous std::vector<double> per field, so that the bond loops stream
 * through memory and can be handed to kernels as std::span views.
 *
 * Layout, ready for a later MPI decomposition:
 * - particles [0, n_owned) are owned by this process;
 * - particles [n_owned, size()) are ghosts: copies of particles owned by
 *   another process, needed because they lie within a horizon of an owned
 *   one. Today every particle is owned (n_ghost() == 0).
 * - global_id[i] names particle i across processes and does not change when
 *   particles are renumbered or distributed. The seeder numbers particles
 *   0, 1, ... in lattice order (rows of constant y, increasing x, rows by
 *   increasing y), and this is also the storage order of a fresh set.
 *
 * Only the reference configuration lives here (positions, volumes); other
 * modules keep their per-particle fields (displacement, velocity, ...) in
 * arrays of the same length and order.
 */
#include <peridsif/base/point.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace peridsif::particles
{
  /// Particles in the reference configuration, one array per field.
  class ParticleSet
  {
  public:
    /// Reference x coordinates (m).
    std::vector<double> x;
    /// Reference y coordinates (m).
    std::vector<double> y;
    /// Volume of each particle: for a 2D plate the area per unit thickness
    /// of its Voronoi cell clipped to the domain (m^2).
    std::vector<double> volume;
    /// Global id of each particle (stable across processes).
    std::vector<std::uint64_t> global_id;
    /// Particles [0, n_owned) are owned, [n_owned, size()) are ghosts.
    std::size_t n_owned = 0;
    /// The nominal particle spacing d the set was seeded with (m).
    double spacing = 0.;

    /// Number of particles, owned and ghosts.
    std::size_t size() const { return x.size(); }
    /// Number of ghost particles: size() - n_owned.
    std::size_t n_ghost() const { return size() - n_owned; }
    /// Reference position of particle @p i (m).
    Point2 position(const std::size_t i) const { return {x[i], y[i]}; }
    /// All reference positions, in storage order (a copy).
    std::vector<Point2> positions() const;
    /// Reserve room for @p n particles in every array.
    void reserve(std::size_t n);
    /**
     * Append an owned particle. Only valid while the set holds no ghosts
     * (owned particles precede ghosts).
     * @param[in] position reference position (m)
     * @param[in] particle_volume its volume (m^2)
     * @param[in] id its global id
     */
    void add_owned_particle(const Point2 &position, double particle_volume, std::uint64_t id);
    /// Throw peridsif::Error unless every array has size() entries and
    /// n_owned <= size().
    void check_consistency() const;
  };
} // namespace peridsif::particles
