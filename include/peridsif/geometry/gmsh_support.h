#pragma once
/**
 * @file gmsh_support.h
 * What every user of gmsh's C++ API in the project shares: gmsh is a
 * process-wide singleton, so all sessions take one mutex; errors it throws
 * or logs become peridsif::Error; .geo files are opened with DefineConstant
 * overrides; meshes are written to temporary directories that are removed
 * afterwards.
 */
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>

namespace peridsif::geometry
{
  /// The one mutex that every gmsh session of the process holds (not
  /// recursive: do not open a session while holding it).
  std::mutex &gmsh_mutex();

  /// A fresh directory under the system temporary directory, removed (with
  /// its contents) when the object goes out of scope.
  class TemporaryDirectory
  {
  public:
    /// @param[in] prefix the start of the directory's name, e.g. "peridsif-mesh"
    explicit TemporaryDirectory(const std::string &prefix);
    ~TemporaryDirectory();
    TemporaryDirectory(const TemporaryDirectory &)            = delete;
    TemporaryDirectory &operator=(const TemporaryDirectory &) = delete;

    std::filesystem::path path;
  };

  /**
   * One gmsh session: holds gmsh_mutex(), initialises gmsh silent (no
   * terminal output, no abort on error) with its logger on and the ONELAB
   * database cleared (DefineConstant values with a Name live there and survive
   * finalize(): an old value would override the file's); clears the model and
   * the database and finalises on exit.
   */
  class GmshSession
  {
  public:
    GmshSession();
    ~GmshSession();
    GmshSession(const GmshSession &)            = delete;
    GmshSession &operator=(const GmshSession &) = delete;

  private:
    std::lock_guard<std::mutex> lock;
  };

  /**
   * Run @p f inside a GmshSession, turning whatever gmsh throws, or logs as an
   * "Error" line, into peridsif::Error("gmsh failed to <what> '<file>'<context>:
   * <message>") on one line; a peridsif::Error from @p f passes through.
   */
  void gmsh_call(const std::string &what, const std::string &file, const std::function<void()> &f,
                 const std::string &context = "");

  /**
   * gmsh::open(@p file), with @p overrides of its DefineConstant values: if
   * there are any, through a wrapper .geo @p wrapper (which sets them and
   * includes @p file) written for the purpose.
   * @throws peridsif::Error if the file name holds a double quote or the
   *   wrapper cannot be written
   */
  void open_with_overrides(const std::string &file, const std::map<std::string, double> &overrides,
                           const std::filesystem::path &wrapper);
} // namespace peridsif::geometry
