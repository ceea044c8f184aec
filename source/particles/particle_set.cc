#include <peridsif/base/exceptions.h>
#include <peridsif/particles/particle_set.h>

#include <string>

namespace peridsif::particles
{
  std::vector<Point2> ParticleSet::positions() const
  {
    std::vector<Point2> result(size());
    for (std::size_t i = 0; i < size(); ++i)
      result[i] = position(i);
    return result;
  }

  void ParticleSet::reserve(const std::size_t n)
  {
    x.reserve(n);
    y.reserve(n);
    volume.reserve(n);
    global_id.reserve(n);
  }

  void ParticleSet::add_owned_particle(const Point2 &position, const double particle_volume,
                                       const std::uint64_t id)
  {
    require(n_ghost() == 0, "ParticleSet::add_owned_particle: the set already holds ghost "
                            "particles; owned particles must come first");
    x.push_back(position.x);
    y.push_back(position.y);
    volume.push_back(particle_volume);
    global_id.push_back(id);
    n_owned = size();
  }

  void ParticleSet::check_consistency() const
  {
    const std::size_t n = size();
    require(y.size() == n && volume.size() == n && global_id.size() == n,
            "ParticleSet: arrays of different lengths (x " + std::to_string(x.size()) + ", y " +
                std::to_string(y.size()) + ", volume " + std::to_string(volume.size()) +
                ", global_id " + std::to_string(global_id.size()) + ")");
    require(n_owned <= n, "ParticleSet: n_owned = " + std::to_string(n_owned) +
                              " exceeds the number of particles " + std::to_string(n));
  }
} // namespace peridsif::particles
