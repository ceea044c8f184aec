#include <peridsif/base/exceptions.h>
#include <peridsif/geometry/gmsh_support.h>

#include <cstdlib>

namespace peridsif::geometry
{
  std::mutex &gmsh_mutex()
  {
    static std::mutex mutex;
    return mutex;
  }

  TemporaryDirectory::TemporaryDirectory(const std::string &prefix)
  {
    const auto  base    = std::filesystem::temp_directory_path();
    std::string pattern = (base / (prefix + "-XXXXXX")).string();
    if (mkdtemp(pattern.data()) == nullptr)
      throw Error("cannot create a temporary directory under " + base.string());
    path = pattern;
  }

  TemporaryDirectory::~TemporaryDirectory()
  {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
} // namespace peridsif::geometry
