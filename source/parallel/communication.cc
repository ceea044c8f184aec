#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/particles/domain_locator.h>
#include <peridsif/particles/voronoi.h>

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <thread>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <sstream>

namespace peridsif::parallel
{
  namespace
  {
    constexpr int halo_tag = 71;

    void check(const int code, const char *what)
    {
      if (code != MPI_SUCCESS)
        throw Error(std::string("MPI error in ") + what);
    }
  } // namespace

  bool launched_by_mpi()
  {
    for (const char *name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "PMI_RANK"})
      if (std::getenv(name))
        return true;
    return false;
  }

  bool mpi_active()
  {
    int initialised = 0, finalised = 0;
    MPI_Initialized(&initialised);
    if (!initialised)
      return false;
    MPI_Finalized(&finalised);
    return !finalised;
  }

  unsigned int rank()
  {
    if (!mpi_active())
      return 0;
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return static_cast<unsigned int>(r);
  }

  unsigned int n_ranks()
  {
    if (!mpi_active())
      return 1;
    int n = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &n);
    return static_cast<unsigned int>(n);
  }

  void sum(std::vector<double> &values)
  {
    if (!mpi_active() || values.empty())
      return;
    check(MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE,
                        MPI_SUM, MPI_COMM_WORLD),
          "a sum over the processes");
  }

  double sum(const double value)
  {
    std::vector<double> v{value};
    sum(v);
    return v[0];
  }

  double max(const double value)
  {
    if (!mpi_active())
      return value;
    double result = value;
    check(MPI_Allreduce(&value, &result, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD),
          "a maximum over the processes");
    return result;
  }

  bool all(const bool condition)
  {
    if (!mpi_active())
      return condition;
    int local = condition ? 1 : 0, global = 0;
    check(MPI_Allreduce(&local, &global, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD),
          "a check on every process");
    return global == 1;
  }

  bool same_everywhere(const std::uint64_t value)
  {
    if (!mpi_active())
      return true;
    std::uint64_t low = value, high = value;
    MPI_Allreduce(MPI_IN_PLACE, &low, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &high, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD);
    return low == high;
  }

  void barrier()
  {
    if (mpi_active())
      MPI_Barrier(MPI_COMM_WORLD);
  }

  std::string broadcast(const std::string &text)
  {
    if (!mpi_active())
      return text;
    unsigned long size = text.size();
    MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG, 0, MPI_COMM_WORLD);
    std::string result = rank() == 0 ? text : std::string(size, ' ');
    MPI_Bcast(result.data(), static_cast<int>(size), MPI_CHAR, 0, MPI_COMM_WORLD);
    return result;
  }

  void broadcast(std::vector<double> &values)
  {
    if (mpi_active() && !values.empty())
      MPI_Bcast(values.data(), static_cast<int>(values.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
  }

  void require_everywhere(const bool condition, const std::string &message)
  {
    if (!mpi_active())
      {
        require(condition, message);
        return;
      }
    // the lowest failing rank's message goes to everyone
    const int me    = static_cast<int>(rank());
    int       first = condition ? static_cast<int>(n_ranks()) : me;
    MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == static_cast<int>(n_ranks()))
      return;
    unsigned long size = message.size();
    MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG, first, MPI_COMM_WORLD);
    std::string text = me == first ? message : std::string(size, ' ');
    MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, first, MPI_COMM_WORLD);
    throw Error(text);
  }

  // ------------------------------------------------------------------ bisect
  namespace
  {
    void bisect_range(const std::vector<Point2> &points, std::vector<std::uint32_t> &index,
                      const std::size_t begin, const std::size_t end, const unsigned int part0,
                      const unsigned int n_parts, std::vector<unsigned int> &part)
    {
      if (n_parts == 1 || end - begin <= 1)
        {
          for (std::size_t k = begin; k < end; ++k)
            part[index[k]] = part0;
          return;
        }
      double x0 = points[index[begin]].x, x1 = x0, y0 = points[index[begin]].y, y1 = y0;
      for (std::size_t k = begin; k < end; ++k)
        {
          const Point2 &p = points[index[k]];
          x0 = std::min(x0, p.x), x1 = std::max(x1, p.x);
          y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
        }
      const bool         along_x = x1 - x0 >= y1 - y0;
      const unsigned int n_left  = n_parts / 2;
      const std::size_t  n       = end - begin;
      const std::size_t  k_split = begin + static_cast<std::size_t>(
                                            (n * n_left) / n_parts); // n < 2e8 particles: no overflow
      // a strict order (coordinate, then index): the split set is unique
      const auto less = [&](const std::uint32_t a, const std::uint32_t b) {
        const double ca = along_x ? points[a].x : points[a].y;
        const double cb = along_x ? points[b].x : points[b].y;
        return ca < cb || (ca == cb && a < b);
      };
      std::nth_element(index.begin() + begin, index.begin() + k_split, index.begin() + end, less);
      bisect_range(points, index, begin, k_split, part0, n_left, part);
      bisect_range(points, index, k_split, end, part0 + n_left, n_parts - n_left, part);
    }
  } // namespace

  std::vector<unsigned int> bisect(const std::vector<Point2> &points, const unsigned int n_parts)
  {
    require(n_parts >= 1, "bisect: at least one part");
    std::vector<std::uint32_t> index(points.size());
    std::iota(index.begin(), index.end(), 0u);
    std::vector<unsigned int> part(points.size(), 0);
    bisect_range(points, index, 0, points.size(), 0, n_parts, part);
    return part;
  }

  // -------------------------------------------------------------------- Halo
  void Halo::exchange(const std::vector<std::vector<double> *> &arrays) const
  {
    start(arrays);
    finish();
  }

  void Halo::start(const std::vector<std::vector<double> *> &arrays) const
  {
    require(m_pending.arrays.empty(), "Halo::start: an exchange is already under way");
    if (neighbours.empty() || arrays.empty())
      return;
    const auto        start_time = std::chrono::steady_clock::now();
    const std::size_t n_arrays   = arrays.size();
    auto             &p          = m_pending;
    p.arrays                     = arrays;
    p.requests.clear();
    p.receive.resize(neighbours.size());
    p.send.resize(neighbours.size());
    for (std::size_t k = 0; k < neighbours.size(); ++k)
      {
        const auto &nb = neighbours[k];
        p.receive[k].resize(n_arrays * (nb.ghost_end - nb.ghost_begin));
        if (!p.receive[k].empty())
          {
            p.requests.emplace_back();
            check(MPI_Irecv(p.receive[k].data(), static_cast<int>(p.receive[k].size()),
                            MPI_DOUBLE, static_cast<int>(nb.rank), halo_tag, MPI_COMM_WORLD,
                            &p.requests.back()),
                  "the halo exchange");
          }
      }
    for (std::size_t k = 0; k < neighbours.size(); ++k)
      {
        const auto &nb     = neighbours[k];
        auto       &buffer = p.send[k];
        buffer.resize(n_arrays * nb.send.size());
        for (std::size_t a = 0; a < n_arrays; ++a)
          {
            const double *values = arrays[a]->data();
            double       *out    = buffer.data() + a * nb.send.size();
            for (std::size_t s = 0; s < nb.send.size(); ++s)
              out[s] = values[nb.send[s]];
          }
        if (!buffer.empty())
          {
            p.requests.emplace_back();
            check(MPI_Isend(buffer.data(), static_cast<int>(buffer.size()), MPI_DOUBLE,
                            static_cast<int>(nb.rank), halo_tag, MPI_COMM_WORLD,
                            &p.requests.back()),
                  "the halo exchange");
            ++m_statistics.messages;
            m_statistics.bytes += sizeof(double) * buffer.size();
          }
      }
    m_statistics.seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  }

  void Halo::finish() const
  {
    auto &p = m_pending;
    if (p.arrays.empty())
      return;
    const auto start_time = std::chrono::steady_clock::now();
    check(MPI_Waitall(static_cast<int>(p.requests.size()), p.requests.data(),
                      MPI_STATUSES_IGNORE),
          "the halo exchange");
    for (std::size_t k = 0; k < neighbours.size(); ++k)
      {
        const auto       &nb = neighbours[k];
        const std::size_t m  = nb.ghost_end - nb.ghost_begin;
        for (std::size_t a = 0; a < p.arrays.size(); ++a)
          std::copy_n(p.receive[k].data() + a * m, m, p.arrays[a]->data() + nb.ghost_begin);
      }
    p.arrays.clear();
    ++m_statistics.exchanges;
    m_statistics.seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  }

  std::size_t Halo::n_received() const
  {
    std::size_t n = 0;
    for (const auto &nb : neighbours)
      n += nb.ghost_end - nb.ghost_begin;
    return n;
  }

  std::size_t Halo::n_sent() const
  {
    std::size_t n = 0;
    for (const auto &nb : neighbours)
      n += nb.send.size();
    return n;
  }

  // -------------------------------------------------------------- distribute
  std::unique_ptr<LocalParticles> distribute(const std::vector<Point2> &all,
                                             const geometry::Domain   &domain,
                                             const double              reach,
                                             const double              spacing)
  {
    const std::size_t  n       = all.size();
    const unsigned int n_parts = n_ranks();
    const unsigned int me      = rank();
    if (n < n_parts)
      {
        std::ostringstream message;
        message << "the plate has " << n << " particles for " << n_parts
                << " MPI processes: run with at most " << n << " processes (mpirun -np)";
        throw Error(message.str());
      }
    require(reach > 0. && spacing > 0., "distribute: the reach and spacing must be > 0");
    const std::vector<unsigned int> part = bisect(all, n_parts);

    // Owned particles in a grid of cells of the Voronoi reach; every other
    // particle within reach (ghost) or reach + 30 d (Voronoi neighbourhood).
    // (the helper points near the plate's edges, placed 4 to 10 spacings
    // from the nearest particle, are Delaunay neighbours of edge particles)
    const double margin = reach + 30. * spacing;
    double       x0 = all[0].x, x1 = x0, y0 = all[0].y, y1 = y0;
    for (const auto &p : all)
      x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y),
      y1 = std::max(y1, p.y);
    const long nx = std::max(1L, static_cast<long>((x1 - x0) / margin) + 1);
    const long ny = std::max(1L, static_cast<long>((y1 - y0) / margin) + 1);
    const auto cell_x = [&](const double x) {
      return std::min(nx - 1, std::max(0L, static_cast<long>((x - x0) / margin)));
    };
    const auto cell_y = [&](const double y) {
      return std::min(ny - 1, std::max(0L, static_cast<long>((y - y0) / margin)));
    };
    std::vector<std::size_t>   start(nx * ny + 1, 0);
    std::vector<std::uint32_t> owned;
    for (std::size_t i = 0; i < n; ++i)
      if (part[i] == me)
        {
          owned.push_back(static_cast<std::uint32_t>(i));
          ++start[cell_y(all[i].y) * nx + cell_x(all[i].x) + 1];
        }
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<std::uint32_t> cell_members(owned.size());
    {
      std::vector<std::size_t> fill(start.begin(), start.end() - 1);
      for (const auto i : owned)
        cell_members[fill[cell_y(all[i].y) * nx + cell_x(all[i].x)]++] = i;
    }
    // 0: far, 1: Voronoi neighbourhood only, 2: ghost
    std::vector<std::uint8_t> near(n, 0);
    const double              reach2 = reach * reach, margin2 = margin * margin;
    for (std::size_t i = 0; i < n; ++i)
      {
        if (part[i] == me)
          continue;
        const long cx = cell_x(all[i].x), cy = cell_y(all[i].y);
        double     best = margin2;
        for (long jy = std::max(0L, cy - 1); jy <= std::min(ny - 1, cy + 1) && best >= reach2; ++jy)
          for (long jx = std::max(0L, cx - 1); jx <= std::min(nx - 1, cx + 1); ++jx)
            {
              const long c = jy * nx + jx;
              for (std::size_t k = start[c]; k < start[c + 1]; ++k)
                {
                  const Point2 &q  = all[cell_members[k]];
                  const double  dx = q.x - all[i].x, dy = q.y - all[i].y;
                  best             = std::min(best, dx * dx + dy * dy);
                }
              if (best < reach2)
                break;
            }
        near[i] = best < reach2 ? 2 : best < margin2 ? 1 : 0;
      }

    auto local      = std::make_unique<LocalParticles>();
    local->n_global = n;
    local->n_owned  = owned.size();
    // ghosts by owner, then by global id
    std::vector<std::vector<std::uint32_t>> ghosts_of(n_parts);
    std::vector<std::uint32_t>              neighbourhood; // Voronoi only
    for (std::size_t i = 0; i < n; ++i)
      if (near[i] == 2)
        ghosts_of[part[i]].push_back(static_cast<std::uint32_t>(i));
      else if (near[i] == 1)
        neighbourhood.push_back(static_cast<std::uint32_t>(i));
    std::vector<std::uint32_t> order(owned);
    for (unsigned int r = 0; r < n_parts; ++r)
      {
        if (!ghosts_of[r].empty())
          {
            Halo::Neighbour nb;
            nb.rank        = r;
            nb.ghost_begin = order.size();
            nb.ghost_end   = order.size() + ghosts_of[r].size();
            local->halo.neighbours.push_back(nb);
          }
        order.insert(order.end(), ghosts_of[r].begin(), ghosts_of[r].end());
      }
    const std::size_t n_local = order.size();
    local->positions.resize(2 * n_local);
    local->global_id.resize(n_local);
    std::vector<Point2> voronoi_points;
    voronoi_points.reserve(n_local + neighbourhood.size());
    for (std::size_t k = 0; k < n_local; ++k)
      {
        const Point2 &p            = all[order[k]];
        local->positions[2 * k]     = p.x;
        local->positions[2 * k + 1] = p.y;
        local->global_id[k]         = order[k];
        voronoi_points.push_back(p);
      }
    for (const auto i : neighbourhood)
      voronoi_points.push_back(all[i]);

    // Voronoi volumes of the piece and its ghosts (their cells lie within
    // a few spacings, inside the neighbourhood), the same tiles as seeding.
    const particles::DomainLocator locator(domain, 4. * spacing);
    auto volumes = particles::voronoi_volumes(voronoi_points, locator, n);
    volumes.resize(n_local);
    local->volumes = std::move(volumes);

    // The send lists: each process asks each owner for its ghosts' ids.
    std::vector<int> send_counts(n_parts, 0), receive_counts(n_parts, 0);
    for (unsigned int r = 0; r < n_parts; ++r)
      send_counts[r] = static_cast<int>(ghosts_of[r].size());
    check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT,
                       MPI_COMM_WORLD),
          "the halo set-up");
    std::vector<int> send_displs(n_parts, 0), receive_displs(n_parts, 0);
    for (unsigned int r = 1; r < n_parts; ++r)
      {
        send_displs[r]    = send_displs[r - 1] + send_counts[r - 1];
        receive_displs[r] = receive_displs[r - 1] + receive_counts[r - 1];
      }
    std::vector<std::uint32_t> requested, wanted;
    for (unsigned int r = 0; r < n_parts; ++r)
      requested.insert(requested.end(), ghosts_of[r].begin(), ghosts_of[r].end());
    wanted.resize(receive_displs[n_parts - 1] + receive_counts[n_parts - 1]);
    check(MPI_Alltoallv(requested.data(), send_counts.data(), send_displs.data(), MPI_UINT32_T,
                        wanted.data(), receive_counts.data(), receive_displs.data(), MPI_UINT32_T,
                        MPI_COMM_WORLD),
          "the halo set-up");
    for (unsigned int r = 0; r < n_parts; ++r)
      {
        if (receive_counts[r] == 0)
          continue;
        auto it = std::find_if(local->halo.neighbours.begin(), local->halo.neighbours.end(),
                               [r](const Halo::Neighbour &nb) { return nb.rank == r; });
        if (it == local->halo.neighbours.end())
          {
            Halo::Neighbour nb;
            nb.rank        = r;
            nb.ghost_begin = nb.ghost_end = n_local;
            local->halo.neighbours.push_back(nb);
            it = local->halo.neighbours.end() - 1;
          }
        for (int k = 0; k < receive_counts[r]; ++k)
          {
            const std::uint32_t gid = wanted[receive_displs[r] + k];
            const auto          pos = std::lower_bound(owned.begin(), owned.end(), gid);
            require(pos != owned.end() && *pos == gid, "the halo set-up: a ghost of another owner");
            it->send.push_back(static_cast<std::uint32_t>(pos - owned.begin()));
          }
      }
    std::sort(local->halo.neighbours.begin(), local->halo.neighbours.end(),
              [](const Halo::Neighbour &a, const Halo::Neighbour &b) { return a.rank < b.rank; });

    // The ghosts' volumes from their owners: one value per particle everywhere.
    local->halo.exchange({&local->volumes});

    Distribution &d = local->distribution;
    d.n_owned       = local->n_owned;
    d.global_id     = &local->global_id;
    d.sum           = [](std::vector<double> &values) { parallel::sum(values); };
    d.max           = [](std::vector<double> &values) {
      if (mpi_active() && !values.empty())
        MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE,
                      MPI_MAX, MPI_COMM_WORLD);
    };
    {
      std::vector<std::uint32_t> owned_index(local->n_owned);
      std::iota(owned_index.begin(), owned_index.end(), 0u);
      local->owned = std::make_unique<Gather>(owned_index, local->global_id);
    }
    const Gather     *owned_gather = local->owned.get();
    const std::size_t n_local_all  = n_local;
    d.root                         = me == 0;
    d.gather_to_root = [owned_gather](const std::vector<double> &values, const unsigned int c) {
      return owned_gather->gather(values, c);
    };
    d.scatter_from_root = [owned_gather, n_local_all](const std::vector<double> &values,
                                                      const unsigned int         c) {
      return owned_gather->scatter(values, c, n_local_all);
    };
    const Halo *halo = &local->halo;
    d.update_ghosts  = [halo](const std::vector<std::vector<double> *> &arrays) {
      halo->exchange(arrays);
    };
    d.start_ghost_update = [halo](const std::vector<std::vector<double> *> &arrays) {
      halo->start(arrays);
    };
    d.finish_ghost_update = [halo]() { halo->finish(); };
    return local;
  }

  // ------------------------------------------------------------------ Gather
  Gather::Gather(const std::vector<std::uint32_t> &selection,
                 const std::vector<std::uint64_t> &global_id)
    : m_selection(selection)
  {
    std::vector<std::uint64_t> ids(selection.size());
    for (std::size_t k = 0; k < selection.size(); ++k)
      ids[k] = global_id[selection[k]];
    const unsigned int n_parts = n_ranks();
    const int          count   = static_cast<int>(selection.size());
    if (!mpi_active())
      {
        m_counts = {count};
        m_order.resize(ids.size());
        std::iota(m_order.begin(), m_order.end(), 0);
        std::sort(m_order.begin(), m_order.end(),
                  [&](const std::size_t a, const std::size_t b) { return ids[a] < ids[b]; });
        for (const auto k : m_order)
          m_ids.push_back(ids[k]);
        return;
      }
    m_counts.assign(n_parts, 0);
    check(MPI_Gather(&count, 1, MPI_INT, m_counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD),
          "a gather to rank 0");
    std::vector<int> displs(n_parts, 0);
    for (unsigned int r = 1; r < n_parts; ++r)
      displs[r] = displs[r - 1] + m_counts[r - 1];
    std::vector<std::uint64_t> received;
    if (rank() == 0)
      received.resize(displs[n_parts - 1] + m_counts[n_parts - 1]);
    check(MPI_Gatherv(ids.data(), count, MPI_UINT64_T, received.data(), m_counts.data(),
                      displs.data(), MPI_UINT64_T, 0, MPI_COMM_WORLD),
          "a gather to rank 0");
    if (rank() != 0)
      return;
    m_order.resize(received.size());
    std::iota(m_order.begin(), m_order.end(), 0);
    std::sort(m_order.begin(), m_order.end(),
              [&](const std::size_t a, const std::size_t b) { return received[a] < received[b]; });
    for (const auto k : m_order)
      m_ids.push_back(received[k]);
  }

  std::vector<double> Gather::scatter(const std::vector<double> &values,
                                      const unsigned int         components,
                                      const std::size_t          n_local) const
  {
    std::vector<double> mine(components * m_selection.size());
    if (mpi_active())
      {
        const unsigned int n_parts = n_ranks();
        std::vector<int>    counts(n_parts, 0), displs(n_parts, 0);
        std::vector<double> send;
        if (rank() == 0)
          {
            require(values.size() == components * m_order.size(),
                    "Gather::scatter: rank 0 needs one value per gathered particle");
            for (unsigned int r = 0; r < n_parts; ++r)
              {
                counts[r] = static_cast<int>(components) * m_counts[r];
                displs[r] = r == 0 ? 0 : displs[r - 1] + counts[r - 1];
              }
            send.resize(values.size());
            for (std::size_t k = 0; k < m_order.size(); ++k)
              for (unsigned int c = 0; c < components; ++c)
                send[components * m_order[k] + c] = values[components * k + c];
          }
        check(MPI_Scatterv(send.data(), counts.data(), displs.data(), MPI_DOUBLE, mine.data(),
                           static_cast<int>(mine.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD),
              "a scatter from rank 0");
      }
    else
      for (std::size_t k = 0; k < m_order.size(); ++k)
        for (unsigned int c = 0; c < components; ++c)
          mine[components * m_order[k] + c] = values[components * k + c];
    std::vector<double> result(components * n_local, 0.);
    for (std::size_t j = 0; j < m_selection.size(); ++j)
      for (unsigned int c = 0; c < components; ++c)
        result[components * m_selection[j] + c] = mine[components * j + c];
    return result;
  }

  std::vector<double> Gather::gather(const std::vector<double> &values,
                                     const unsigned int         components) const
  {
    std::vector<double> local(components * m_selection.size());
    for (std::size_t k = 0; k < m_selection.size(); ++k)
      for (unsigned int c = 0; c < components; ++c)
        local[components * k + c] = values[components * m_selection[k] + c];
    std::vector<double> received;
    if (mpi_active())
      {
        const unsigned int n_parts = n_ranks();
        std::vector<int>   counts(n_parts, 0), displs(n_parts, 0);
        if (rank() == 0)
          for (unsigned int r = 0; r < n_parts; ++r)
            {
              counts[r] = static_cast<int>(components) * m_counts[r];
              displs[r] = r == 0 ? 0 : displs[r - 1] + counts[r - 1];
            }
        if (rank() == 0)
          received.resize(components * m_order.size());
        check(MPI_Gatherv(local.data(), static_cast<int>(local.size()), MPI_DOUBLE,
                          received.data(), counts.data(), displs.data(), MPI_DOUBLE, 0,
                          MPI_COMM_WORLD),
              "a gather to rank 0");
        if (rank() != 0)
          return {};
      }
    else
      received = std::move(local);
    std::vector<double> result(components * m_order.size());
    for (std::size_t k = 0; k < m_order.size(); ++k)
      for (unsigned int c = 0; c < components; ++c)
        result[components * k + c] = received[components * m_order[k] + c];
    return result;
  }
} // namespace peridsif::parallel

namespace peridsif::parallel
{
  namespace
  {
    MPI_Comm error_channel = MPI_COMM_NULL;
  }

  void start()
  {
    if (mpi_active() && error_channel == MPI_COMM_NULL)
      MPI_Comm_dup(MPI_COMM_WORLD, &error_channel);
  }

  int report_error(const std::string &line, const int code, const double wait_seconds)
  {
    if (!mpi_active() || n_ranks() == 1 || error_channel == MPI_COMM_NULL)
      {
        std::cerr << line << std::endl;
        return code;
      }
    MPI_Request request;
    MPI_Ibarrier(error_channel, &request);
    const auto start_time = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count() <
           wait_seconds)
      {
        int done = 0;
        MPI_Test(&request, &done, MPI_STATUS_IGNORE);
        if (done)
          {
            if (rank() == 0)
              std::cerr << line << std::endl;
            return code;
          }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    std::cerr << line << " (MPI rank " << rank() << " of " << n_ranks()
              << "; stopping the other processes)" << std::endl;
    MPI_Abort(MPI_COMM_WORLD, code);
    return code;
  }
} // namespace peridsif::parallel
