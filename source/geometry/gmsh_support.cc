#include <peridsif/base/exceptions.h>
#include <peridsif/base/text.h>
#include <peridsif/geometry/gmsh_support.h>

#include <gmsh.h>

#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <vector>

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

  GmshSession::GmshSession()
      : lock(gmsh_mutex())
  {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::option::setNumber("General.AbortOnError", 0);
    gmsh::logger::start();
    gmsh::onelab::clear();
  }

  GmshSession::~GmshSession()
  {
    try
      {
        gmsh::logger::stop();
        gmsh::clear();
        gmsh::onelab::clear();
      }
    catch (...)
      {
      }
    try
      {
        gmsh::finalize();
      }
    catch (...)
      {
      }
  }

  void gmsh_call(const std::string &what, const std::string &file, const std::function<void()> &f,
                 const std::string &context)
  {
    std::string message;
    try
      {
        f();
        std::vector<std::string> log;
        gmsh::logger::get(log);
        for (const std::string &line : log)
          if (line.rfind("Error", 0) == 0)
            {
              const std::size_t colon = line.find(':');
              message                 = colon == std::string::npos ? line : line.substr(colon + 1);
              break;
            }
        if (message.empty())
          return;
      }
    catch (const Error &)
      {
        throw;
      }
    catch (const std::string &e)
      {
        message = e;
      }
    catch (const char *e)
      {
        message = e;
      }
    catch (const std::exception &e)
      {
        message = e.what();
      }
    catch (...)
      {
        message = "unknown error";
      }
    throw Error("gmsh failed to " + what + " '" + file + "'" + context + ": " +
                text::one_line(message));
  }

  void open_with_overrides(const std::string &file, const std::map<std::string, double> &overrides,
                           const std::filesystem::path &wrapper)
  {
    const std::string absolute = std::filesystem::absolute(file).string();
    if (overrides.empty())
      {
        gmsh::open(absolute);
        return;
      }
    require(absolute.find('"') == std::string::npos,
            "mesh file name '" + file + "' must not contain a double quote");
    std::ofstream out(wrapper);
    out << std::setprecision(17);
    out << "// DefineConstant overrides of " << absolute << ", written by PeriDSIF\n";
    for (const auto &[name, value] : overrides)
      out << name << " = " << value << ";\n";
    out << "Include \"" << absolute << "\";\n";
    out.close();
    require(out.good(), "cannot write " + wrapper.string());
    gmsh::open(wrapper.string());
  }
} // namespace peridsif::geometry
