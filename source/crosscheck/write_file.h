#pragma once
// Private to the crosscheck module: how its files are written.
#include <peridsif/base/exceptions.h>
#include <peridsif/parallel/communication.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace peridsif::crosscheck::internal
{
  /// Write @p content to @p file (its folder created) through FILE.part and a
  /// rename, so that a run stopped half way never leaves a truncated file.
  /// A distributed run's files come from rank 0 (the others write nothing).
  inline void write_file(const std::filesystem::path &file, const std::string &content)
  {
    if (parallel::rank() != 0)
      return;
    if (file.has_parent_path())
      std::filesystem::create_directories(file.parent_path());
    const std::filesystem::path partial = file.string() + ".part";
    {
      std::ofstream out(partial);
      require(static_cast<bool>(out << content), "cannot write '" + file.string() + "'");
    }
    std::filesystem::rename(partial, file);
  }
} // namespace peridsif::crosscheck::internal
