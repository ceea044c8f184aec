#pragma once
/**
 * @file gmsh_support.h
 * What every user of gmsh's C++ API in the project shares: gmsh is a
 * process-wide singleton, so all sessions take one mutex, and meshes are
 * written to temporary directories that are removed afterwards.
 */
#include <filesystem>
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
} // namespace peridsif::geometry
