#pragma once
/**
 * @file field_writer.h
 * Particle fields as HDF5 + XDMF, a time series ParaView opens directly.
 * The coordinates go once into particles.h5; each output time into its own
 * fields_NNNNNN.h5, closed before the XDMF index is rewritten (atomically,
 * through a temporary file and a rename). A run killed half way therefore
 * leaves an index that names only complete files.
 */
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace peridsif::io
{
  /// One named field: n_components values per particle, interleaved.
  struct Field
  {
    std::string                name;
    unsigned int               n_components = 1;
    const std::vector<double> *values       = nullptr;
  };

  class FieldWriter
  {
  public:
    /// Write the particle coordinates (interleaved x y, m) into
    /// @p directory/particles.h5; the index is @p directory/fields.xdmf.
    FieldWriter(const std::string &directory, const std::vector<double> &positions);
    /**
     * A distributed run's series, written collectively (parallel HDF5 over
     * MPI-IO; every process calls this and write()): this process holds the
     * particles whose rows in the datasets are @p rows (ascending; in a
     * distributed run their global ids), of @p n_rows in all, with their
     * @p positions first in every array it passes. The files are those of
     * one process holding every particle; rank 0 writes the index.
     */
    FieldWriter(const std::string                &directory,
                const std::vector<double>        &positions,
                const std::vector<std::uint64_t> &rows,
                std::size_t                       n_rows);

    /// Write the fields of one output time and rewrite the index.
    void write(double time, const std::vector<Field> &fields);

    const std::string &index_file() const { return m_index; }

    /// The output times written so far (for a checkpoint).
    std::vector<double> times() const;
    /// Continue the series of a run restarted from a checkpoint: its first
    /// @p times.size() files (each with the fields of @p layout: name and
    /// components) are kept in the index, the next write() follows them.
    /// @throws peridsif::Error if one of those files is missing
    void resume(const std::vector<double>                              &times,
                const std::vector<std::pair<std::string, unsigned int>> &layout);

  private:
    static std::string file_name(std::size_t index);
    struct Entry
    {
      double                                            time;
      std::string                                       file;
      std::vector<std::pair<std::string, unsigned int>> fields;
    };
    std::string        m_directory;
    std::string        m_index;
    std::size_t        m_n_particles = 0;
    std::vector<Entry> m_entries;
    bool               m_collective = false;
    bool               m_root       = true;
    std::size_t        m_n_local    = 0;
    std::vector<std::pair<std::size_t, std::size_t>> m_runs; ///< (first row, count)
  };

  /// Append-only CSV file, flushed after every row.
  class CsvWriter
  {
  public:
    CsvWriter(const std::string &file, const std::string &header);
    void row(const std::vector<double> &values);
    void row(const std::string &line);

  private:
    std::string m_file;
  };
} // namespace peridsif::io
