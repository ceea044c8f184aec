#include <peridsif/base/exceptions.h>
#include <peridsif/io/field_writer.h>

#include <hdf5.h>
#include <mpi.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace peridsif::io
{
  namespace
  {
    void write_dataset(const hid_t file, const std::string &name, const std::vector<double> &data,
                       const std::size_t rows, const unsigned int columns)
    {
      hsize_t     dims[2] = {rows, columns};
      const hid_t space   = H5Screate_simple(columns > 1 ? 2 : 1, dims, nullptr);
      const hid_t set     = H5Dcreate2(file, name.c_str(), H5T_NATIVE_DOUBLE, space,
                                   H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      const herr_t status = set < 0 ? -1 :
                                      H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
                                               H5P_DEFAULT, data.data());
      if (set >= 0)
        H5Dclose(set);
      H5Sclose(space);
      require(status >= 0, "cannot write the HDF5 dataset '" + name + "'");
    }

    hid_t create_file(const std::string &path)
    {
      const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
      require(file >= 0, "cannot create the HDF5 file '" + path + "'");
      return file;
    }

    /// Collective (MPI-IO) versions: every process writes its rows, the
    /// runs of consecutive @p runs (first row, count) of the whole dataset.
    hid_t create_file_collective(const std::string &path)
    {
      const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
      H5Pset_fapl_mpio(access, MPI_COMM_WORLD, MPI_INFO_NULL);
      const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
      H5Pclose(access);
      // every process learns whether the file opened (no one waits alone)
      int ok = file >= 0 ? 1 : 0;
      MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
      if (!ok && file >= 0)
        H5Fclose(file);
      require(ok == 1, "cannot create the HDF5 file '" + path + "'");
      return file;
    }

    void write_dataset_collective(const hid_t file, const std::string &name,
                                  const std::vector<double> &data, const std::size_t n_local,
                                  const std::size_t                                    n_rows,
                                  const std::vector<std::pair<std::size_t, std::size_t>> &runs,
                                  const unsigned int columns)
    {
      hsize_t     dims[2] = {n_rows, columns};
      const int   rank    = columns > 1 ? 2 : 1;
      const hid_t space   = H5Screate_simple(rank, dims, nullptr);
      const hid_t set = H5Dcreate2(file, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT,
                                   H5P_DEFAULT, H5P_DEFAULT);
      H5Sselect_none(space);
      for (const auto &[first, count] : runs)
        {
          hsize_t start[2] = {first, 0}, block[2] = {count, columns};
          H5Sselect_hyperslab(space, H5S_SELECT_OR, start, nullptr, block, nullptr);
        }
      hsize_t     local[2] = {n_local, columns};
      const hid_t memory   = H5Screate_simple(rank, local, nullptr);
      if (n_local == 0)
        H5Sselect_none(memory);
      const hid_t transfer = H5Pcreate(H5P_DATASET_XFER);
      H5Pset_dxpl_mpio(transfer, H5FD_MPIO_COLLECTIVE);
      const herr_t status =
        set < 0 ? -1 : H5Dwrite(set, H5T_NATIVE_DOUBLE, memory, space, transfer, data.data());
      H5Pclose(transfer);
      H5Sclose(memory);
      if (set >= 0)
        H5Dclose(set);
      H5Sclose(space);
      int ok = status >= 0 ? 1 : 0;
      MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
      require(ok == 1, "cannot write the HDF5 dataset '" + name + "'");
    }
  } // namespace

  FieldWriter::FieldWriter(const std::string &directory, const std::vector<double> &positions)
    : m_directory(directory)
    , m_index((std::filesystem::path(directory) / "fields.xdmf").string())
    , m_n_particles(positions.size() / 2)
  {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    std::filesystem::create_directories(directory);
    const hid_t file = create_file((std::filesystem::path(directory) / "particles.h5").string());
    write_dataset(file, "/coordinates", positions, m_n_particles, 2);
    H5Fclose(file);
  }

  FieldWriter::FieldWriter(const std::string                &directory,
                           const std::vector<double>        &positions,
                           const std::vector<std::uint64_t> &rows,
                           const std::size_t                 n_rows)
    : m_directory(directory)
    , m_index((std::filesystem::path(directory) / "fields.xdmf").string())
    , m_n_particles(n_rows)
    , m_collective(true)
    , m_n_local(rows.size())
  {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    require(positions.size() >= 2 * rows.size(), "FieldWriter: fewer positions than rows");
    for (std::size_t k = 0; k < rows.size(); ++k)
      {
        require(rows[k] < n_rows && (k == 0 || rows[k] > rows[k - 1]),
                "FieldWriter: the rows must ascend and lie in the dataset");
        if (!m_runs.empty() && m_runs.back().first + m_runs.back().second == rows[k])
          ++m_runs.back().second;
        else
          m_runs.emplace_back(rows[k], 1);
      }
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    m_root = rank == 0;
    if (m_root)
      std::filesystem::create_directories(directory);
    MPI_Barrier(MPI_COMM_WORLD);
    const hid_t file =
      create_file_collective((std::filesystem::path(directory) / "particles.h5").string());
    write_dataset_collective(file, "/coordinates", positions, m_n_local, n_rows, m_runs, 2);
    H5Fclose(file);
  }

  std::string FieldWriter::file_name(const std::size_t index)
  {
    std::ostringstream name;
    name << "fields_" << std::setw(6) << std::setfill('0') << index << ".h5";
    return name.str();
  }

  std::vector<double> FieldWriter::times() const
  {
    std::vector<double> t;
    for (const auto &e : m_entries)
      t.push_back(e.time);
    return t;
  }

  void FieldWriter::resume(const std::vector<double>                              &times,
                           const std::vector<std::pair<std::string, unsigned int>> &layout)
  {
    m_entries.clear();
    for (std::size_t k = 0; k < times.size(); ++k)
      {
        const std::string name = file_name(k);
        require(std::filesystem::is_regular_file(std::filesystem::path(m_directory) / name),
                "cannot restart: the field file '" +
                  (std::filesystem::path(m_directory) / name).string() + "' is missing");
        m_entries.push_back({times[k], name, layout});
      }
  }

  void FieldWriter::write(const double time, const std::vector<Field> &fields)
  {
    const std::string name = file_name(m_entries.size());
    const std::string path = (std::filesystem::path(m_directory) / name).string();
    const hid_t       file = m_collective ? create_file_collective(path) : create_file(path);
    Entry             entry{time, name, {}};
    try
      {
        for (const auto &f : fields)
          {
            if (m_collective)
              {
                require(f.values && f.values->size() >= m_n_local * f.n_components,
                        "field '" + f.name + "' has the wrong size");
                write_dataset_collective(file, "/" + f.name, *f.values, m_n_local, m_n_particles,
                                         m_runs, f.n_components);
              }
            else
              {
                require(f.values && f.values->size() == m_n_particles * f.n_components,
                        "field '" + f.name + "' has the wrong size");
                write_dataset(file, "/" + f.name, *f.values, m_n_particles, f.n_components);
              }
            entry.fields.emplace_back(f.name, f.n_components);
          }
      }
    catch (...)
      {
        H5Fclose(file); // (collective in a distributed run: every process is here)
        throw;
      }
    H5Fclose(file);
    m_entries.push_back(entry);
    if (!m_root)
      return; // rank 0 writes the index

    // Rewrite the index through a temporary file, so it is never half written.
    const std::string tmp = m_index + ".tmp";
    {
      std::ofstream out(tmp);
      require(static_cast<bool>(out), "cannot write '" + tmp + "'");
      out << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
          << "<Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
      out << std::setprecision(12);
      for (const auto &e : m_entries)
        {
          out << "<Grid Name=\"t\" GridType=\"Uniform\">\n<Time Value=\"" << e.time << "\"/>\n"
              << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << m_n_particles
              << "\" NodesPerElement=\"1\"/>\n"
              << "<Geometry GeometryType=\"XY\">\n<DataItem Dimensions=\"" << m_n_particles
              << " 2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">particles.h5:/"
                 "coordinates</DataItem>\n</Geometry>\n";
          for (const auto &[field, components] : e.fields)
            {
              const char *type = components == 1 ? "Scalar" : components == 2 ? "Vector" :
                                                                                 "Tensor";
              // XDMF has no 2-vector or 2x2 tensor type: tag 2 components as
              // a vector (ParaView pads it) and 4 as a matrix.
              if (components != 1 && components != 2)
                type = "Matrix";
              out << "<Attribute Name=\"" << field << "\" AttributeType=\"" << type
                  << "\" Center=\"Node\">\n<DataItem Dimensions=\"" << m_n_particles;
              if (components > 1)
                out << " " << components;
              out << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << e.file << ":/"
                  << field << "</DataItem>\n</Attribute>\n";
            }
          out << "</Grid>\n";
        }
      out << "</Grid>\n</Domain>\n</Xdmf>\n";
      require(static_cast<bool>(out), "cannot write '" + tmp + "'");
    }
    std::filesystem::rename(tmp, m_index);
  }

  CsvWriter::CsvWriter(const std::string &file, const std::string &header)
    : m_file(file)
  {
    std::ofstream out(file, std::ios::trunc);
    require(static_cast<bool>(out), "cannot write '" + file + "'");
    out << header << '\n';
  }

  void CsvWriter::row(const std::string &line)
  {
    std::ofstream out(m_file, std::ios::app);
    out << line << '\n';
    out.flush();
    require(static_cast<bool>(out), "cannot append to '" + m_file + "'");
  }

  void CsvWriter::row(const std::vector<double> &values)
  {
    std::ostringstream line;
    line << std::setprecision(10);
    for (std::size_t k = 0; k < values.size(); ++k)
      line << (k ? "," : "") << values[k];
    row(line.str());
  }
} // namespace peridsif::io
