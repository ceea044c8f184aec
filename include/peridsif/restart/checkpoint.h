#pragma once
/**
 * @file checkpoint.h
 * Checkpoint files: the complete state of a run, written atomically and read
 * back only into the run that wrote it.
 *
 * A checkpoint is a sequence of named records (doubles, integers, bytes,
 * text) behind a header that names the run's kind ("pd", "fem"), the
 * format version and the build that wrote it, and a trailing FNV-1a hash of
 * everything before it. It is written to NAME.tmp, flushed to disk (fsync)
 * and renamed over NAME, so a run killed at any moment leaves either the
 * previous checkpoint or the new one, never half of one. A reader checks
 * the header, the hash and each record's name and size, and refuses, with
 * one line naming what differs, a checkpoint of another kind, build, case
 * or particle set (Reader::expect()).
 */
#include <cstdint>
#include <string>
#include <vector>

namespace peridsif::restart
{
  /// FNV-1a, 64 bits, over raw bytes: a fingerprint of arrays and text.
  class Hash
  {
  public:
    Hash &add(const void *data, std::size_t n_bytes);
    Hash &add(const std::string &text);
    Hash &add(double value) { return add(&value, sizeof value); }
    Hash &add(std::uint64_t value) { return add(&value, sizeof value); }
    template <typename T>
    Hash &add(const std::vector<T> &values)
    {
      add(std::uint64_t(values.size()));
      return add(values.data(), values.size() * sizeof(T));
    }
    std::uint64_t value() const { return m_value; }

  private:
    std::uint64_t m_value = 14695981039346656037ull;
  };

  /// The build that wrote a checkpoint: the project's version and the
  /// source tree's commit when it was configured (with "-dirty" for local
  /// changes); a checkpoint from another build is refused.
  std::string build_id();

  class Writer;
  class Reader;

  /// One record of a run's fingerprint: written as @p name with @p writer,
  /// or, with @p reader, compared with the checkpoint's (Reader::expect()).
  void fingerprint_record(Writer *writer, Reader *reader, const std::string &name,
                          std::uint64_t value, const std::string &what);

  /// Cut @p file (a history a run appends to) back to its first @p bytes,
  /// the length a checkpoint recorded, so that the restarted run appends
  /// without duplicates. @throws peridsif::Error if it is shorter.
  void cut_back(const std::string &file, std::uint64_t bytes);

  /// The checkpoint file of an output folder.
  std::string checkpoint_file(const std::string &directory);

  class Writer
  {
  public:
    explicit Writer(const std::string &kind);
    void put(const std::string &name, const std::vector<double> &values);
    void put(const std::string &name, const std::vector<std::uint64_t> &values);
    void put(const std::string &name, const std::vector<std::uint8_t> &values);
    void put(const std::string &name, double value);
    void put(const std::string &name, std::uint64_t value);
    void put(const std::string &name, const std::string &text);
    /// Write everything to @p file atomically (temporary file, fsync, rename).
    void commit(const std::string &file) const;
    std::size_t size() const { return m_buffer.size(); }

  private:
    void record(const std::string &name, char type, const void *data, std::size_t n_bytes);
    std::string m_buffer;
  };

  class Reader
  {
  public:
    /// Read and check @p file: header of @p kind, this build, intact hash.
    Reader(const std::string &file, const std::string &kind);
    std::vector<double>        get_doubles(const std::string &name);
    std::vector<std::uint64_t> get_integers(const std::string &name);
    std::vector<std::uint8_t>  get_bytes(const std::string &name);
    double                     get_double(const std::string &name);
    std::uint64_t              get_integer(const std::string &name);
    std::string                get_text(const std::string &name);

    /// The next record is @p name holding @p value; otherwise an Error
    /// saying that the checkpoint belongs to another run (@p what differs).
    void expect(const std::string &name, std::uint64_t value, const std::string &what);
    void expect(const std::string &name, const std::string &value, const std::string &what);

    const std::string &file() const { return m_file; }

  private:
    std::string next(const std::string &name, char type);
    std::string m_file;
    std::string m_buffer;
    std::size_t m_position = 0;
  };
} // namespace peridsif::restart
