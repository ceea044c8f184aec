/**
 * @file text.cc
 * Small text helpers shared by the readers of case files and meshes.
 */
#include <peridsif/base/text.h>

#include <cctype>
#include <sstream>
#include <utility>

namespace peridsif::text
{
  std::string trim(const std::string &text)
  {
    const auto begin = text.find_first_not_of(" \t\r\n");
    if (begin == std::string::npos)
      return "";
    const auto end = text.find_last_not_of(" \t\r\n");
    return text.substr(begin, end - begin + 1);
  }

  std::string one_line(const std::string &text)
  {
    std::string result;
    bool        blank = false;
    for (const char c : text)
      {
        const auto u = static_cast<unsigned char>(c);
        if (std::isspace(u) || std::iscntrl(u)) // control characters too: one line on any terminal
          blank = !result.empty();
        else
          {
            if (blank)
              result += ' ';
            blank = false;
            result += c;
          }
      }
    return result;
  }

  std::vector<std::string> split_list(const std::string &text, const char separator)
  {
    std::vector<std::string> items;
    std::stringstream        stream(text);
    std::string              item;
    while (std::getline(stream, item, separator))
      {
        std::string trimmed = trim(item);
        if (!trimmed.empty())
          items.push_back(std::move(trimmed));
      }
    return items;
  }

  std::optional<double> to_double(const std::string &text)
  {
    try
      {
        std::size_t  used  = 0;
        const double value = std::stod(text, &used);
        if (trim(text.substr(used)).empty())
          return value;
      }
    catch (...)
      {}
    return std::nullopt;
  }
} // namespace peridsif::text
