#pragma once
/**
 * @file distribution.h
 * How the per-particle arrays of a distributed run are laid out and combined
 * across processes, as the particle modules see it: no MPI here (the
 * parallel module fills the hooks).
 *
 * Every per-particle array holds the owned particles first, [0, n_owned),
 * then the ghosts: copies of particles other processes own, within the bond
 * reach of an owned one. Sums over particles take the owned ones only and
 * then sum() over the processes; ghost values come from their owners through
 * update_ghosts(). On one process every hook is empty and n_owned covers
 * every particle.
 */
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

namespace peridsif
{
  struct Distribution
  {
    /// The owned particles lead every per-particle array.
    std::size_t n_owned = std::numeric_limits<std::size_t>::max();
    /// Global id of each local particle (owned and ghosts).
    const std::vector<std::uint64_t> *global_id = nullptr;
    /// Element-wise sum of @p values over the processes, in place (every
    /// process gets the same result).
    std::function<void(std::vector<double> &values)> sum;
    /// Element-wise maximum over the processes, in place.
    std::function<void(std::vector<double> &values)> max;
    /// Copy the owners' values into the ghost entries of the listed arrays
    /// (one value per local particle each), in one exchange.
    std::function<void(const std::vector<std::vector<double> *> &arrays)> update_ghosts;
    /// update_ghosts() in two halves: start() sends and posts the receives,
    /// finish() waits and fills the ghosts; work in between overlaps the
    /// messages. One update at a time.
    std::function<void(const std::vector<std::vector<double> *> &arrays)> start_ghost_update;
    std::function<void()>                                                  finish_ghost_update;

    /// The owned particles' @p values (components per local particle) of
    /// every process, on rank 0 in global-id order (empty elsewhere).
    std::function<std::vector<double>(const std::vector<double> &values, unsigned int components)>
      gather_to_root;
    /// The inverse: rank 0's @p values of the whole plate (global-id order)
    /// to every process's owned particles (ghost entries 0).
    std::function<std::vector<double>(const std::vector<double> &values, unsigned int components)>
      scatter_from_root;
    /// Whether this is rank 0 (the one that holds gathered data).
    bool root = true;

    bool distributed() const { return static_cast<bool>(sum); }
    /// The number of owned particles among @p n local ones.
    std::size_t owned(const std::size_t n) const { return n < n_owned ? n : n_owned; }
    /// @p value summed over the processes (itself on one process).
    double sum_of(const double value) const
    {
      if (!sum)
        return value;
      std::vector<double> v{value};
      sum(v);
      return v[0];
    }
    /// The maximum of @p value over the processes.
    double max_of(const double value) const
    {
      if (!max)
        return value;
      std::vector<double> v{value};
      max(v);
      return v[0];
    }
  };
} // namespace peridsif
