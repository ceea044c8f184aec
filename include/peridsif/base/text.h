#pragma once
/**
 * @file text.h
 * Small text helpers shared by the readers of case files and meshes: trimming,
 * collapsing a message onto one line, splitting a list and reading a number.
 */
#include <optional>
#include <string>
#include <vector>

namespace peridsif::text
{
  /**
   * The text without its leading and trailing blanks (spaces, tabs, carriage
   * returns and newlines).
   *
   * @param text The text to trim.
   * @return The trimmed text; empty if @p text is blank.
   */
  std::string trim(const std::string &text);

  /**
   * The text on one line: every run of white space and control characters (as
   * std::isspace, std::iscntrl: newlines, NUL bytes, escapes) becomes
   * one space, and leading and trailing white space is dropped.
   *
   * @param text A text of one or more lines, such as an exception message.
   * @return The collapsed line.
   */
  std::string one_line(const std::string &text);

  /**
   * Split "a, b ,c" into its trimmed, non-empty items.
   *
   * @param text The list.
   * @param separator The character between two items.
   * @return The items in order; blank items are left out.
   */
  std::vector<std::string> split_list(const std::string &text, char separator = ',');

  /**
   * Read @p text as one floating-point number (std::stod): leading and
   * trailing blanks are allowed, anything else after the number is not.
   * Infinities and NaN are returned as read; callers that need a finite value
   * check it.
   *
   * @param text The text to read.
   * @return The number, or std::nullopt if @p text is not a number or is out
   *   of the range of double.
   */
  std::optional<double> to_double(const std::string &text);
} // namespace peridsif::text
