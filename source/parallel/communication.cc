#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/domain.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/particles/domain_locator.h>
#include <peridsif/particles/seeding.h>
#include <peridsif/particles/voronoi.h>

#include <mpi.h>
#include <zoltan.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <numeric>
#include <sstream>
#include <thread>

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

  // --------------------------------------------------------------- partition
  namespace
  {
    /// What Zoltan's query functions read: this process's band of particles.
    struct ZoltanObjects
    {
      const std::vector<Point2> *points   = nullptr;
      std::uint64_t              first_id = 0;
    };

    int zoltan_count(void *data, int *error)
    {
      *error = ZOLTAN_OK;
      return static_cast<int>(static_cast<ZoltanObjects *>(data)->points->size());
    }

    void zoltan_objects(void *data, int, int, ZOLTAN_ID_PTR global_ids, ZOLTAN_ID_PTR local_ids,
                        int, float *, int *error)
    {
      const auto *objects = static_cast<ZoltanObjects *>(data);
      for (std::size_t k = 0; k < objects->points->size(); ++k)
        {
          global_ids[k] = static_cast<ZOLTAN_ID_TYPE>(objects->first_id + k);
          local_ids[k]  = static_cast<ZOLTAN_ID_TYPE>(k);
        }
      *error = ZOLTAN_OK;
    }

    int zoltan_dimension(void *, int *error)
    {
      *error = ZOLTAN_OK;
      return 2;
    }

    void zoltan_coordinates(void *data, int, int, int n, ZOLTAN_ID_PTR, ZOLTAN_ID_PTR local_ids,
                            int, double *coordinates, int *error)
    {
      const auto &points = *static_cast<ZoltanObjects *>(data)->points;
      for (int k = 0; k < n; ++k)
        {
          coordinates[2 * k]     = points[local_ids[k]].x;
          coordinates[2 * k + 1] = points[local_ids[k]].y;
        }
      *error = ZOLTAN_OK;
    }

    void check_zoltan(const int code, const char *what)
    {
      if (code != ZOLTAN_OK)
        throw Error(std::string("Zoltan failed in ") + what);
    }
  } // namespace

  std::vector<unsigned int> partition(const std::vector<Point2> &band, const std::uint64_t first_id)
  {
    const unsigned int n_parts = n_ranks();
    if (!mpi_active() || n_parts == 1)
      return std::vector<unsigned int>(band.size(), 0);
    float version = 0.;
    check_zoltan(Zoltan_Initialize(0, nullptr, &version), "Zoltan_Initialize");
    Zoltan_Struct *zz = Zoltan_Create(MPI_COMM_WORLD);
    require(zz != nullptr, "Zoltan_Create failed");
    // RCB cuts each box across its longer side where the counts on either
    // side match the parts there; the cut positions come from MPI
    // reductions in a fixed order, so the same band gives the same pieces.
    const std::string parts = std::to_string(n_parts);
    for (const auto &[name, value] : std::vector<std::pair<const char *, const char *>>{
             {"DEBUG_LEVEL", "0"}, // before LB_METHOD, which it would announce
             {"LB_METHOD", "RCB"},
             {"NUM_GID_ENTRIES", "1"},
             {"NUM_LID_ENTRIES", "1"},
             {"OBJ_WEIGHT_DIM", "0"},
             {"RETURN_LISTS", "EXPORT"},
             {"NUM_GLOBAL_PARTS", parts.c_str()},
             {"IMBALANCE_TOL", "1.001"},
             {"RCB_RECTILINEAR_BLOCKS", "0"},
             {"KEEP_CUTS", "0"}})
      Zoltan_Set_Param(zz, name, value);
    ZoltanObjects objects{&band, first_id};
    Zoltan_Set_Num_Obj_Fn(zz, zoltan_count, &objects);
    Zoltan_Set_Obj_List_Fn(zz, zoltan_objects, &objects);
    Zoltan_Set_Num_Geom_Fn(zz, zoltan_dimension, &objects);
    Zoltan_Set_Geom_Multi_Fn(zz, zoltan_coordinates, &objects);

    int           changes = 0, n_gid = 0, n_lid = 0, n_import = 0, n_export = 0;
    ZOLTAN_ID_PTR import_gids = nullptr, import_lids = nullptr, export_gids = nullptr,
                  export_lids = nullptr;
    int *import_procs = nullptr, *import_parts = nullptr, *export_procs = nullptr,
        *export_parts = nullptr;
    const int code    = Zoltan_LB_Partition(zz, &changes, &n_gid, &n_lid, &n_import, &import_gids,
                                            &import_lids, &import_procs, &import_parts, &n_export,
                                            &export_gids, &export_lids, &export_procs, &export_parts);
    // (ZOLTAN_WARN: a usable partition, e.g. less balanced than asked)
    const bool                usable = code == ZOLTAN_OK || code == ZOLTAN_WARN;
    std::vector<unsigned int> part(band.size(), rank());
    if (usable)
      for (int k = 0; k < n_export; ++k) // the objects that move, and the process they go to
        part[export_lids[k]] = static_cast<unsigned int>(export_procs[k]);
    Zoltan_LB_Free_Part(&import_gids, &import_lids, &import_procs, &import_parts);
    Zoltan_LB_Free_Part(&export_gids, &export_lids, &export_procs, &export_parts);
    Zoltan_Destroy(&zz);
    require_everywhere(usable, "Zoltan's recursive coordinate bisection failed");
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
            check(MPI_Irecv(p.receive[k].data(), static_cast<int>(p.receive[k].size()), MPI_DOUBLE,
                            static_cast<int>(nb.rank), halo_tag, MPI_COMM_WORLD,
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
    check(MPI_Waitall(static_cast<int>(p.requests.size()), p.requests.data(), MPI_STATUSES_IGNORE),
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
  namespace
  {
    /// A particle on its way to another process: global id (exact in a
    /// double below 2^53) and position.
    struct Carried
    {
      double id, x, y;
    };

    /// The counts an MPI_Alltoallv receives for @p send_counts, and the
    /// displacements of both sides: {receive counts, send displs, receive displs}.
    std::array<std::vector<int>, 3> exchange_counts(const std::vector<int> &send_counts,
                                                    const char             *what)
    {
      const std::size_t n_parts = send_counts.size();
      std::vector<int> receive_counts(n_parts), send_displs(n_parts, 0), receive_displs(n_parts, 0);
      check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT,
                         MPI_COMM_WORLD),
            what);
      for (std::size_t r = 1; r < n_parts; ++r)
        {
          send_displs[r]    = send_displs[r - 1] + send_counts[r - 1];
          receive_displs[r] = receive_displs[r - 1] + receive_counts[r - 1];
        }
      return {{receive_counts, send_displs, receive_displs}};
    }

    /// Every process sends outgoing[r] to process r; returns what each
    /// process r sent here (incoming[r]).
    std::vector<std::vector<Carried>>
    send_particles(const std::vector<std::vector<Carried>> &outgoing)
    {
      const unsigned int n_parts = n_ranks();
      std::vector<int>   send_counts(n_parts);
      for (unsigned int r = 0; r < n_parts; ++r)
        send_counts[r] = static_cast<int>(3 * outgoing[r].size());
      const auto [receive_counts, send_displs, receive_displs] =
          exchange_counts(send_counts, "the particle distribution");
      std::vector<double> send, receive(receive_displs.back() + receive_counts.back());
      send.reserve(send_displs.back() + send_counts.back());
      for (const auto &list : outgoing)
        for (const auto &c : list)
          send.insert(send.end(), {c.id, c.x, c.y});
      check(MPI_Alltoallv(send.data(), send_counts.data(), send_displs.data(), MPI_DOUBLE,
                          receive.data(), receive_counts.data(), receive_displs.data(), MPI_DOUBLE,
                          MPI_COMM_WORLD),
            "the particle distribution");
      std::vector<std::vector<Carried>> incoming(n_parts);
      for (unsigned int r = 0; r < n_parts; ++r)
        for (int k = receive_displs[r]; k < receive_displs[r] + receive_counts[r]; k += 3)
          incoming[r].push_back({receive[k], receive[k + 1], receive[k + 2]});
      return incoming;
    }

    /**
     * The distribution of the particles @p band, global ids @p first_id
     * onwards (each process its own band), @p n_global in all: pieces by
     * partition(), each piece sent to its process, then every particle within
     * reach + 30 spacings of another piece's box to that process, which keeps
     * those within @p reach of its particles as ghosts and the others for the
     * Voronoi cells.
     */
    std::unique_ptr<LocalParticles> distribute_band(std::vector<Point2>     band,
                                                    const std::uint64_t     first_id,
                                                    const std::size_t       n_global,
                                                    const geometry::Domain &domain,
                                                    const double reach, const double spacing,
                                                    const particles::Lattice *lattice = nullptr)
    {
      const unsigned int n_parts = n_ranks();
      const unsigned int me      = rank();
      if (n_global < n_parts)
        {
          std::ostringstream message;
          message << "the plate has " << n_global << " particles for " << n_parts
                  << " MPI processes: run with at most " << n_global << " processes (mpirun -np)";
          throw Error(message.str());
        }
      require(reach > 0. && spacing > 0., "distribute: the reach and spacing must be > 0");

      // This process's piece, by global id.
      std::vector<std::uint64_t> owned_id;
      std::vector<Point2>        owned_point;
      {
        const std::vector<unsigned int>   part = partition(band, first_id);
        std::vector<std::vector<Carried>> outgoing(n_parts);
        for (std::size_t k = 0; k < band.size(); ++k)
          outgoing[part[k]].push_back({static_cast<double>(first_id + k), band[k].x, band[k].y});
        std::vector<Point2>().swap(band);
        std::vector<Carried> mine;
        for (auto &list : send_particles(outgoing))
          mine.insert(mine.end(), list.begin(), list.end());
        std::sort(mine.begin(), mine.end(),
                  [](const Carried &a, const Carried &b) { return a.id < b.id; });
        for (const auto &c : mine)
          owned_id.push_back(static_cast<std::uint64_t>(c.id)), owned_point.push_back({c.x, c.y});
      }
      require_everywhere(!owned_id.empty(),
                         "the partition left an MPI process without particles: run with fewer "
                         "processes (mpirun -np)");

      // Every particle within the margin of another piece's box goes there.
      // (the helper points near the plate's edges, placed 4 to 10 spacings
      // from the nearest particle, are Delaunay neighbours of edge particles)
      const double        margin = reach + 30. * spacing;
      std::vector<double> boxes(4 * n_parts);
      {
        double box[4] = {owned_point[0].x, owned_point[0].y, owned_point[0].x, owned_point[0].y};
        for (const auto &q : owned_point)
          box[0] = std::min(box[0], q.x), box[1] = std::min(box[1], q.y),
          box[2] = std::max(box[2], q.x), box[3] = std::max(box[3], q.y);
        check(MPI_Allgather(box, 4, MPI_DOUBLE, boxes.data(), 4, MPI_DOUBLE, MPI_COMM_WORLD),
              "the particle distribution");
      }
      std::vector<Carried>      candidate; // other pieces' particles near this one
      std::vector<unsigned int> owner;
      {
        std::vector<std::vector<Carried>> outgoing(n_parts);
        for (std::size_t k = 0; k < owned_point.size(); ++k)
          for (unsigned int r = 0; r < n_parts; ++r)
            {
              const Point2 &q = owned_point[k];
              const double *b = boxes.data() + 4 * r;
              if (r != me && q.x >= b[0] - margin && q.y >= b[1] - margin && q.x <= b[2] + margin &&
                  q.y <= b[3] + margin)
                outgoing[r].push_back({static_cast<double>(owned_id[k]), q.x, q.y});
            }
        const auto incoming = send_particles(outgoing);
        for (unsigned int r = 0; r < n_parts; ++r)
          for (const auto &c : incoming[r])
            candidate.push_back(c), owner.push_back(r);
      }

      // Owned particles in a grid of cells of the margin; each candidate's
      // distance to the nearest: a ghost within reach, else a Voronoi
      // neighbour within the margin.
      double x0 = owned_point[0].x, x1 = x0, y0 = owned_point[0].y, y1 = y0;
      for (const auto &q : owned_point)
        x0 = std::min(x0, q.x), x1 = std::max(x1, q.x), y0 = std::min(y0, q.y),
        y1 = std::max(y1, q.y);
      for (const auto &c : candidate)
        x0 = std::min(x0, c.x), x1 = std::max(x1, c.x), y0 = std::min(y0, c.y),
        y1 = std::max(y1, c.y);
      const long nx     = std::max(1L, static_cast<long>((x1 - x0) / margin) + 1);
      const long ny     = std::max(1L, static_cast<long>((y1 - y0) / margin) + 1);
      const auto cell_x = [&](const double x) {
        return std::min(nx - 1, std::max(0L, static_cast<long>((x - x0) / margin)));
      };
      const auto cell_y = [&](const double y) {
        return std::min(ny - 1, std::max(0L, static_cast<long>((y - y0) / margin)));
      };
      std::vector<std::size_t> start(nx * ny + 1, 0);
      for (const auto &q : owned_point)
        ++start[cell_y(q.y) * nx + cell_x(q.x) + 1];
      std::partial_sum(start.begin(), start.end(), start.begin());
      std::vector<std::uint32_t> cell_members(owned_point.size());
      {
        std::vector<std::size_t> fill(start.begin(), start.end() - 1);
        for (std::size_t k = 0; k < owned_point.size(); ++k)
          cell_members[fill[cell_y(owned_point[k].y) * nx + cell_x(owned_point[k].x)]++] =
              static_cast<std::uint32_t>(k);
      }
      // 0: far, 1: Voronoi neighbourhood only, 2: ghost
      std::vector<std::uint8_t> near(candidate.size(), 0);
      const double              reach2 = reach * reach, margin2 = margin * margin;
      for (std::size_t i = 0; i < candidate.size(); ++i)
        {
          const Carried &c  = candidate[i];
          const long     cx = cell_x(c.x), cy = cell_y(c.y);
          double         best = margin2;
          for (long jy = std::max(0L, cy - 1); jy <= std::min(ny - 1, cy + 1) && best >= reach2;
               ++jy)
            for (long jx = std::max(0L, cx - 1); jx <= std::min(nx - 1, cx + 1); ++jx)
              {
                const long cell = jy * nx + jx;
                for (std::size_t k = start[cell]; k < start[cell + 1]; ++k)
                  {
                    const Point2 &q  = owned_point[cell_members[k]];
                    const double  dx = q.x - c.x, dy = q.y - c.y;
                    best = std::min(best, dx * dx + dy * dy);
                  }
                if (best < reach2)
                  break;
              }
          near[i] = best < reach2 ? 2 : best < margin2 ? 1 : 0;
        }

      auto local      = std::make_unique<LocalParticles>();
      local->n_global = n_global;
      local->n_owned  = owned_id.size();
      // ghosts by owner, then by global id (each owner sent its own in that order)
      std::vector<std::vector<std::uint32_t>> ghosts_of(n_parts); // global ids
      std::vector<std::size_t>                ghost_index, neighbourhood;
      for (std::size_t i = 0; i < candidate.size(); ++i)
        if (near[i] == 2)
          ghosts_of[owner[i]].push_back(static_cast<std::uint32_t>(candidate[i].id));
        else if (near[i] == 1)
          neighbourhood.push_back(i);
      for (std::size_t i = 0; i < candidate.size(); ++i) // candidates come by owner
        if (near[i] == 2)
          ghost_index.push_back(i);
      const std::size_t n_local = local->n_owned + ghost_index.size();
      local->positions.resize(2 * n_local);
      local->global_id.resize(n_local);
      std::vector<Point2> voronoi_points;
      voronoi_points.reserve(n_local + neighbourhood.size());
      for (std::size_t k = 0; k < local->n_owned; ++k)
        {
          local->positions[2 * k]     = owned_point[k].x;
          local->positions[2 * k + 1] = owned_point[k].y;
          local->global_id[k]         = owned_id[k];
          voronoi_points.push_back(owned_point[k]);
        }
      {
        std::size_t k = local->n_owned;
        for (unsigned int r = 0; r < n_parts; ++r)
          if (!ghosts_of[r].empty())
            {
              Halo::Neighbour nb;
              nb.rank        = r;
              nb.ghost_begin = k;
              nb.ghost_end   = k + ghosts_of[r].size();
              local->halo.neighbours.push_back(nb);
              k = nb.ghost_end;
            }
      }
      for (std::size_t g = 0; g < ghost_index.size(); ++g)
        {
          const Carried    &c         = candidate[ghost_index[g]];
          const std::size_t k         = local->n_owned + g;
          local->positions[2 * k]     = c.x;
          local->positions[2 * k + 1] = c.y;
          local->global_id[k]         = static_cast<std::uint64_t>(c.id);
          voronoi_points.push_back({c.x, c.y});
        }
      for (const auto i : neighbourhood)
        voronoi_points.push_back({candidate[i].x, candidate[i].y});
      std::vector<Carried>().swap(candidate);

      // Voronoi volumes of the piece and its ghosts (their cells lie within
      // a few spacings, inside the neighbourhood), the same tiles as seeding.
      const particles::DomainLocator locator(domain, 4. * spacing);
      auto volumes = lattice ? particles::lattice_voronoi_volumes(voronoi_points, locator,
                                                                  n_global, *lattice) :
                               particles::voronoi_volumes(voronoi_points, locator, n_global);
      volumes.resize(n_local);
      local->volumes                          = std::move(volumes);
      const std::vector<std::uint64_t> &owned = owned_id;

      // The send lists: each process asks each owner for its ghosts' ids.
      std::vector<int> send_counts(n_parts, 0);
      for (unsigned int r = 0; r < n_parts; ++r)
        send_counts[r] = static_cast<int>(ghosts_of[r].size());
      const auto [receive_counts, send_displs, receive_displs] =
          exchange_counts(send_counts, "the halo set-up");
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
              require(pos != owned.end() && *pos == gid,
                      "the halo set-up: a ghost of another owner");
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
  } // namespace

  std::unique_ptr<LocalParticles> distribute(const std::vector<Point2> &all,
                                             const geometry::Domain &domain, const double reach,
                                             const double spacing)
  {
    // each process starts from its share of the global ids
    const std::size_t  n       = all.size();
    const unsigned int n_parts = n_ranks(), me = rank();
    const std::size_t  begin = n * me / n_parts, end = n * (me + 1) / n_parts;
    return distribute_band(std::vector<Point2>(all.begin() + begin, all.begin() + end), begin, n,
                           domain, reach, spacing);
  }

  std::unique_ptr<LocalParticles> seed_and_distribute(const geometry::Domain       &domain,
                                                      const particles::SeedOptions &options,
                                                      const double                  reach)
  {
    const particles::DomainLocator locator(domain, 4. * options.spacing);
    const particles::Lattice       lattice = particles::lattice_of(locator, options);
    const unsigned int             n_parts = n_ranks(), me = rank();
    // bands of whole rows: each process seeds its own
    const long          row_begin = lattice.n_y * static_cast<long>(me) / n_parts;
    const long          row_end   = lattice.n_y * static_cast<long>(me + 1) / n_parts;
    std::vector<Point2> band      = particles::lattice_points(locator, lattice, row_begin, row_end);
    std::uint64_t       count = band.size(), first_id = 0, n_global = count;
    check(MPI_Exscan(&count, &first_id, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD), "the seeding");
    if (me == 0)
      first_id = 0; // MPI_Exscan leaves rank 0's result undefined
    check(MPI_Allreduce(MPI_IN_PLACE, &n_global, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD),
          "the seeding");
    if (n_global == 0)
      {
        std::ostringstream message;
        message << "Particle spacing " << options.spacing
                << " m is too large for the domain: no lattice point lies inside it";
        throw Error(message.str());
      }
    // The irregular moves draw from one engine in global-id order: each band
    // continues where the band before stopped (a relay through the ranks;
    // the engine skips ahead, so a band costs its own draws).
    if (options.arrangement == particles::Arrangement::irregular)
      {
        std::uint64_t draws = 0;
        if (me > 0)
          check(MPI_Recv(&draws, 1, MPI_UINT64_T, me - 1, halo_tag + 1, MPI_COMM_WORLD,
                         MPI_STATUS_IGNORE),
                "the seeding");
        draws = particles::perturb(band, locator, options, draws);
        if (me + 1 < n_parts)
          check(MPI_Send(&draws, 1, MPI_UINT64_T, me + 1, halo_tag + 1, MPI_COMM_WORLD),
                "the seeding");
      }
    // a regular lattice's cells away from the edges are its squares
    return distribute_band(std::move(band), first_id, n_global, domain, reach, options.spacing,
                           options.arrangement == particles::Arrangement::regular ? &lattice :
                                                                                    nullptr);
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
        const unsigned int  n_parts = n_ranks();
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
        check(MPI_Gatherv(local.data(), static_cast<int>(local.size()), MPI_DOUBLE, received.data(),
                          counts.data(), displs.data(), MPI_DOUBLE, 0, MPI_COMM_WORLD),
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

  std::vector<double> Gather::gather_everywhere(const std::vector<double> &values,
                                                const unsigned int         components) const
  {
    std::vector<double> result = gather(values, components);
    if (mpi_active())
      {
        unsigned long size = result.size();
        check(MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG, 0, MPI_COMM_WORLD), "a broadcast");
        result.resize(size);
        broadcast(result);
      }
    return result;
  }

  void sum_in_rank_order(std::vector<double> &values)
  {
    if (!mpi_active() || n_ranks() == 1)
      return;
    const unsigned int  n_parts = n_ranks();
    const int           n       = static_cast<int>(values.size());
    std::vector<double> all(rank() == 0 ? values.size() * n_parts : 0);
    check(MPI_Gather(values.data(), n, MPI_DOUBLE, all.data(), n, MPI_DOUBLE, 0, MPI_COMM_WORLD),
          "a sum in rank order");
    if (rank() == 0)
      for (int k = 0; k < n; ++k)
        {
          double sum = all[k];
          for (unsigned int r = 1; r < n_parts; ++r)
            sum += all[r * values.size() + k];
          values[k] = sum;
        }
    broadcast(values);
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
