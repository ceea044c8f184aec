#pragma once
/**
 * @file exceptions.h
 * The project's error type. Input and I/O errors are thrown as
 * peridsif::Error with one line that says what is wrong and how to fix it;
 * the command-line program prints that line and exits with status 1.
 */
#include <stdexcept>
#include <string>

namespace peridsif
{
  /// An error in the user's input or in I/O: one clear line for the user.
  class Error : public std::runtime_error
  {
  public:
    explicit Error(const std::string &message)
      : std::runtime_error(message)
    {}
  };

  /// A simulation that stopped because it went unstable.
  class InstabilityError : public Error
  {
  public:
    using Error::Error;
  };

  /// Throw peridsif::Error(@p message) unless @p condition holds.
  inline void require(const bool condition, const std::string &message)
  {
    if (!condition)
      throw Error(message);
  }
} // namespace peridsif
