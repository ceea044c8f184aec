#include <peridsif/base/exceptions.h>
#include <peridsif/restart/checkpoint.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#ifndef PERIDSIF_BUILD_ID
#  define PERIDSIF_BUILD_ID "unknown"
#endif

namespace peridsif::restart
{
  namespace
  {
    // Format: magic, then records [u32 name size][name][type][u64 size][bytes],
    // then the FNV-1a hash of everything before it (u64).
    constexpr char        magic[]        = "PERIDSIF-CHECKPOINT";
    constexpr std::uint64_t format_version = 1;

    template <typename T>
    void append(std::string &buffer, const T &value)
    {
      buffer.append(reinterpret_cast<const char *>(&value), sizeof value);
    }

    const char *type_name(const char type)
    {
      switch (type)
        {
          case 'd': return "doubles";
          case 'u': return "integers";
          case 'b': return "bytes";
          case 't': return "text";
          default: return "unknown";
        }
    }

    /// fsync a file or folder, so that a rename after it survives a crash.
    void sync_path(const std::string &path, const bool directory)
    {
      const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
      if (fd < 0)
        return;
      ::fsync(fd);
      ::close(fd);
    }
  } // namespace

  Hash &Hash::add(const void *data, const std::size_t n_bytes)
  {
    const auto *bytes = static_cast<const unsigned char *>(data);
    for (std::size_t k = 0; k < n_bytes; ++k)
      {
        m_value ^= bytes[k];
        m_value *= 1099511628211ull;
      }
    return *this;
  }

  Hash &Hash::add(const std::string &text)
  {
    add(std::uint64_t(text.size()));
    return add(text.data(), text.size());
  }

  std::string build_id() { return PERIDSIF_BUILD_ID; }

  void fingerprint_record(Writer *writer, Reader *reader, const std::string &name,
                          const std::uint64_t value, const std::string &what)
  {
    if (writer)
      writer->put(name, value);
    else
      reader->expect(name, value, what);
  }

  void cut_back(const std::string &file, const std::uint64_t bytes)
  {
    std::error_code error;
    const auto      length = std::filesystem::file_size(file, error);
    require(!error && length >= bytes, "cannot restart: '" + file +
                                         "' is shorter than at the checkpoint (was it edited?)");
    std::filesystem::resize_file(file, bytes, error);
    require(!error, "cannot restart: cannot cut '" + file + "' back to its checkpoint");
  }

  std::string checkpoint_file(const std::string &directory)
  {
    return (std::filesystem::path(directory.empty() ? "." : directory) / "checkpoint.bin")
      .string();
  }

  // ------------------------------------------------------------------ Writer
  Writer::Writer(const std::string &kind)
  {
    m_buffer.append(magic, sizeof magic);
    put("format version", format_version);
    put("kind", kind);
    put("build", build_id());
  }

  void Writer::record(const std::string &name, const char type, const void *data,
                      const std::size_t n_bytes)
  {
    append(m_buffer, std::uint32_t(name.size()));
    m_buffer += name;
    m_buffer += type;
    append(m_buffer, std::uint64_t(n_bytes));
    m_buffer.append(static_cast<const char *>(data), n_bytes);
  }

  void Writer::put(const std::string &name, const std::vector<double> &values)
  {
    record(name, 'd', values.data(), values.size() * sizeof(double));
  }

  void Writer::put(const std::string &name, const std::vector<std::uint64_t> &values)
  {
    record(name, 'u', values.data(), values.size() * sizeof(std::uint64_t));
  }

  void Writer::put(const std::string &name, const std::vector<std::uint8_t> &values)
  {
    record(name, 'b', values.data(), values.size());
  }

  void Writer::put(const std::string &name, const double value) { record(name, 'd', &value, sizeof value); }

  void Writer::put(const std::string &name, const std::uint64_t value)
  {
    record(name, 'u', &value, sizeof value);
  }

  void Writer::put(const std::string &name, const std::string &text)
  {
    record(name, 't', text.data(), text.size());
  }

  void Writer::commit(const std::string &file) const
  {
    const std::string tmp = file + ".tmp";
    std::FILE        *out = std::fopen(tmp.c_str(), "wb");
    require(out != nullptr, "cannot write the checkpoint '" + tmp + "'");
    const std::uint64_t hash = Hash().add(m_buffer.data(), m_buffer.size()).value();
    bool ok = std::fwrite(m_buffer.data(), 1, m_buffer.size(), out) == m_buffer.size();
    ok      = ok && std::fwrite(&hash, sizeof hash, 1, out) == 1;
    ok      = ok && std::fflush(out) == 0 && ::fsync(::fileno(out)) == 0;
    ok      = std::fclose(out) == 0 && ok;
    if (!ok)
      {
        std::remove(tmp.c_str());
        throw Error("cannot write the checkpoint '" + tmp + "' (disk full?)");
      }
    std::error_code error;
    std::filesystem::rename(tmp, file, error);
    require(!error, "cannot rename the checkpoint '" + tmp + "' to '" + file + "'");
    sync_path(std::filesystem::absolute(file).parent_path().string(), true);
  }

  // ------------------------------------------------------------------ Reader
  Reader::Reader(const std::string &file, const std::string &kind)
    : m_file(file)
  {
    std::ifstream in(file, std::ios::binary);
    require(static_cast<bool>(in), "cannot open the checkpoint '" + file +
                                     "' (was Output/Checkpoint interval set in the run?)");
    m_buffer.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    const std::size_t n_magic = sizeof magic;
    require(m_buffer.size() >= n_magic + sizeof(std::uint64_t) &&
              std::memcmp(m_buffer.data(), magic, n_magic) == 0,
            "'" + file + "' is not a PeriDSIF checkpoint");
    std::uint64_t stored = 0;
    std::memcpy(&stored, m_buffer.data() + m_buffer.size() - sizeof stored, sizeof stored);
    m_buffer.resize(m_buffer.size() - sizeof stored);
    require(Hash().add(m_buffer.data(), m_buffer.size()).value() == stored,
            "the checkpoint '" + file + "' is damaged (its hash does not match its contents)");
    m_position = n_magic;
    require(get_integer("format version") == format_version,
            "the checkpoint '" + file + "' has another format version");
    const std::string stored_kind = get_text("kind");
    require(stored_kind == kind, "the checkpoint '" + file + "' is of a '" + stored_kind +
                                   "' run, not of a '" + kind + "' run");
    const std::string stored_build = get_text("build");
    require(stored_build == build_id(), "the checkpoint '" + file + "' was written by build " +
                                          stored_build + ", not by this one (" + build_id() +
                                          "): rerun the case from the start");
  }

  std::string Reader::next(const std::string &name, const char type)
  {
    const auto fail = [&](const std::string &why) {
      throw Error("the checkpoint '" + m_file + "' does not fit this run: " + why);
    };
    auto read = [&](void *out, const std::size_t n) {
      if (m_position + n > m_buffer.size())
        fail("it ends before the record '" + name + "'");
      std::memcpy(out, m_buffer.data() + m_position, n);
      m_position += n;
    };
    std::uint32_t n_name = 0;
    read(&n_name, sizeof n_name);
    std::string stored_name(n_name, '\0');
    if (n_name > 0)
      read(stored_name.data(), n_name);
    char stored_type = 0;
    read(&stored_type, 1);
    std::uint64_t n_bytes = 0;
    read(&n_bytes, sizeof n_bytes);
    if (stored_name != name)
      fail("record '" + stored_name + "' where '" + name + "' was expected");
    if (stored_type != type)
      fail("record '" + name + "' holds " + type_name(stored_type) + ", not " + type_name(type));
    if (m_position + n_bytes > m_buffer.size())
      fail("the record '" + name + "' is cut short");
    std::string bytes = m_buffer.substr(m_position, n_bytes);
    m_position += n_bytes;
    return bytes;
  }

  std::vector<double> Reader::get_doubles(const std::string &name)
  {
    const std::string   bytes = next(name, 'd');
    std::vector<double> values(bytes.size() / sizeof(double));
    std::memcpy(values.data(), bytes.data(), values.size() * sizeof(double));
    return values;
  }

  std::vector<std::uint64_t> Reader::get_integers(const std::string &name)
  {
    const std::string          bytes = next(name, 'u');
    std::vector<std::uint64_t> values(bytes.size() / sizeof(std::uint64_t));
    std::memcpy(values.data(), bytes.data(), values.size() * sizeof(std::uint64_t));
    return values;
  }

  std::vector<std::uint8_t> Reader::get_bytes(const std::string &name)
  {
    const std::string bytes = next(name, 'b');
    return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
  }

  double Reader::get_double(const std::string &name)
  {
    const auto values = get_doubles(name);
    require(values.size() == 1, "the checkpoint '" + m_file + "' record '" + name +
                                  "' is not one number");
    return values[0];
  }

  std::uint64_t Reader::get_integer(const std::string &name)
  {
    const auto values = get_integers(name);
    require(values.size() == 1, "the checkpoint '" + m_file + "' record '" + name +
                                  "' is not one integer");
    return values[0];
  }

  std::string Reader::get_text(const std::string &name) { return next(name, 't'); }

  void Reader::expect(const std::string &name, const std::uint64_t value, const std::string &what)
  {
    const std::uint64_t stored = get_integer(name);
    if (stored != value)
      {
        // counts are worth showing; fingerprints (hashes) are not
        std::ostringstream message;
        message << "the checkpoint '" << m_file << "' belongs to another run: " << what
                << " differs";
        if (stored < (1ull << 48) && value < (1ull << 48))
          message << " (" << stored << " there, " << value << " here)";
        throw Error(message.str());
      }
  }

  void Reader::expect(const std::string &name, const std::string &value, const std::string &what)
  {
    const std::string stored = get_text(name);
    require(stored == value, "the checkpoint '" + m_file + "' belongs to another run: " + what +
                               " differs");
  }
} // namespace peridsif::restart
