// SPDX-License-Identifier: BSD-3-Clause
#pragma once

/** \file cli_args.h
  * \brief Strict command-line parsing shared by the tools.
  *
  * pcl::console::parse_argument (PCL 1.13) returns -1 both for a missing flag and for a malformed
  * value and keeps a partially parsed float ("-epsilon 0.1x" gives 0.1). Here every token is
  * looked at once: a flag must be known and given at most once, a value must parse completely,
  * and everything else is a positional argument.
  */

#include <cerrno>
#include <exception>
#include <iostream>
#include <ostream>
#include <sstream>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

namespace pcl_ext {
namespace tools {

/** The directory of the running executable with a trailing '/' (Linux: /proc/self/exe), or empty
  * when it cannot be read: where the tools look for their modules and the demo data. */
inline std::string
executableDirectory ()
{
  char self[4096];
  const ssize_t n = ::readlink ("/proc/self/exe", self, sizeof (self) - 1);
  if (n <= 0)
    return {};
  const std::string path (self, static_cast<std::size_t> (n));
  return path.substr (0, path.find_last_of ('/') + 1);
}


/** \brief The file name of \a argv0 (the help's usage lines must not grow with the install path). */
inline std::string programName (const char* argv0)
{
  const std::string s = argv0 ? argv0 : "";
  const std::size_t slash = s.find_last_of ('/');
  return slash == std::string::npos ? s : s.substr (slash + 1);
}

/** \brief Parse all of \a s as a base-10 integer in [lo, hi]. */
inline bool parseInteger (const std::string& s, long long lo, long long hi, long long& value)
{
  if (s.empty () || std::isspace (static_cast<unsigned char> (s[0])))
    return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll (s.c_str (), &end, 10);
  if (errno != 0 || end != s.c_str () + s.size () || v < lo || v > hi)
    return false;
  value = v;
  return true;
}

inline bool parseInt (const std::string& s, int& value)
{
  long long v = 0;
  if (!parseInteger (s, INT32_MIN, INT32_MAX, v))
    return false;
  value = static_cast<int> (v);
  return true;
}

/** \brief Parse all of \a s as a finite floating-point number. */
inline bool parseDouble (const std::string& s, double& value)
{
  if (s.empty () || std::isspace (static_cast<unsigned char> (s[0])))
    return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod (s.c_str (), &end);
  if (errno == ERANGE || end != s.c_str () + s.size () || !std::isfinite (v))
    return false;
  value = v;
  return true;
}

/** \brief Table of flags; parse() fills the targets through the registered setters. */
class ArgParser
{
public:
  /** Setter for a flag with a value: returns false if the value is malformed; \a expected says
    * what was expected, for the error message. */
  using Setter = std::function<bool (const std::string&)>;

  /** \brief The flags added from now on belong to \a group ("" = to every use of the tool); see
    * givenIn(). A tool with several methods tags each method's flags with the method's name. */
  void setGroup (const std::string& group) { group_ = group; }

  /** \brief How -h shows a flag: \a value names its value ("N", "FILE.png"; empty for a switch),
    * \a text says what it does and its default. The help is printed from this table (printHelp),
    * so a flag cannot be accepted without being listed. */
  struct Help
  {
    std::string value;
    std::string text;
  };

  /** \brief The flags and notes added from now on are listed under \a heading in printHelp(). */
  void beginSection (const std::string& heading) { sections_.push_back ({heading, {}}); }
  /** \brief A paragraph of the help, in the current section after the flags added so far. */
  void addNote (const std::string& text) { section ().entries.push_back ({"", text, false}); }
  /** \brief Lines printed as they are (already formatted elsewhere, e.g. the viewer's keys). */
  void addVerbatim (const std::string& text) { section ().entries.push_back ({"", text, true}); }

  void addSwitch (const std::string& name, bool& target, const std::string& text = "")
  {
    add (name, {false, [&target] (const std::string&) { target = true; return true; }, "", group_, {}}, {"", text});
  }
  void addInt (const std::string& name, int& target, const Help& help = {})
  {
    add (name, {true, [&target] (const std::string& v) { return parseInt (v, target); }, "an integer", group_, {}}, help);
  }
  void addDouble (const std::string& name, double& target, const Help& help = {})
  {
    add (name, {true, [&target] (const std::string& v) { return parseDouble (v, target); }, "a number", group_, {}}, help);
  }
  void addString (const std::string& name, std::string& target, const Help& help = {})
  {
    add (name, {true, [&target] (const std::string& v) { target = v; return !v.empty (); }, "a non-empty string", group_, {}},
         help);
  }
  /** An integer in [lo, hi]; \a expected names the range in the error message. */
  void addIntInRange (const std::string& name, int& target, long long lo, long long hi, const std::string& expected,
                      const Help& help = {})
  {
    add (name, {true, [&target, lo, hi] (const std::string& v) {
                  long long value = 0;
                  if (!parseInteger (v, lo, hi, value))
                    return false;
                  target = static_cast<int> (value);
                  return true; }, expected, group_, {}}, help);
  }
  /** Two integers "C,F" (e.g. a limit of the coarsest level and one of the finer levels). */
  void addIntPair (const std::string& name, int& first, int& second, const Help& help = {})
  {
    add (name, {true, [&first, &second] (const std::string& v) {
                  const std::size_t comma = v.find (',');
                  return comma != std::string::npos && parseInt (v.substr (0, comma), first) &&
                         parseInt (v.substr (comma + 1), second); }, "two integers C,F", group_, {}}, help);
  }
  void addCustom (const std::string& name, Setter setter, const std::string& expected, const Help& help = {})
  {
    add (name, {true, std::move (setter), expected, group_, {}}, help);
  }

  /** \brief The whole -h page on stdout: \a preamble (usage and what the tool does), the flag
    * table, \a epilogue (exit codes and the like). */
  void printHelpPage (const std::string& preamble, const std::string& epilogue) const
  {
    std::ostringstream o;
    o << preamble;
    printHelp (o);
    o << epilogue;
    std::cout << o.str () << std::flush;
  }

  /** \brief Every flag in the order added, by section: "  -name VALUE" and its text wrapped at
    * 100 columns from column 24; the first section ends with -h. */
  void printHelp (std::ostream& out) const
  {
    constexpr std::size_t kColumn = 24, kWidth = 100;
    for (std::size_t s = 0; s < sections_.size (); ++s)
    {
      const Section& section = sections_[s];
      if (s > 0)
        out << "\n";
      if (!section.heading.empty ())
        out << section.heading << "\n";
      std::vector<Entry> entries = section.entries;
      if (s == 0)
        entries.push_back ({"-h", "this help", false});
      for (const Entry& e : entries)
      {
        if (e.verbatim)
        {
          out << e.text;
          continue;
        }
        if (e.flag.empty ())
        {
          wrap (out, "", e.text, 2, kWidth);
          continue;
        }
        const Flag& f = e.flag == "-h" ? Flag {} : flags_.at (e.flag);
        std::string left = "  " + e.flag + (f.help.value.empty () ? "" : " " + f.help.value);
        if (left.size () + 1 > kColumn)
        {
          out << left << "\n";
          left.clear ();
        }
        left.resize (kColumn, ' ');
        wrap (out, left, e.flag == "-h" ? e.text : f.help.text, kColumn, kWidth);
      }
    }
  }

  /** \brief Parse argv[1..argc). "-h" and "--help" set help(). \return false with \a error. */
  bool parse (int argc, const char* const* argv, std::vector<std::string>& positionals, std::string& error)
  {
    std::set<std::string> seen;
    for (int i = 1; i < argc; ++i)
    {
      const std::string token = argv[i];
      if (token == "-h" || token == "--help")
      {
        help_ = true;
        continue;
      }
      if (token.size () < 2 || token[0] != '-')
      {
        positionals.push_back (token);
        continue;
      }
      const auto it = flags_.find (token);
      if (it == flags_.end ())
      {
        error = "unknown option '" + token + "' (see -h)";
        return false;
      }
      if (!seen.insert (token).second)
      {
        error = "option '" + token + "' given more than once";
        return false;
      }
      if (!it->second.takes_value)
      {
        it->second.set ("");
        continue;
      }
      if (i + 1 >= argc || flags_.count (argv[i + 1]) != 0)
      {
        error = "option '" + token + "' needs a value (" + it->second.expected + ")";
        return false;
      }
      const std::string value = argv[++i];
      if (!it->second.set (value))
      {
        error = "bad value '" + value + "' for option '" + token + "' (expected " + it->second.expected + ")";
        return false;
      }
    }
    given_ = seen;
    return true;
  }

  bool help () const { return help_; }
  bool given (const std::string& name) const { return given_.count (name) != 0; }
  /** \brief The flags of \a group that were given, in alphabetical order. */
  std::vector<std::string> givenIn (const std::string& group) const
  {
    std::vector<std::string> out;
    for (const std::string& name : given_)
      if (flags_.at (name).group == group)
        out.push_back (name);
    return out;
  }

private:
  struct Flag
  {
    bool takes_value = false;
    Setter set;
    std::string expected;
    std::string group;
    Help help;
  };
  struct Entry
  {
    std::string flag; ///< empty: a note
    std::string text;
    bool verbatim = false;
  };
  struct Section
  {
    std::string heading;
    std::vector<Entry> entries;
  };

  Section& section ()
  {
    if (sections_.empty ())
      sections_.push_back ({"", {}});
    return sections_.back ();
  }
  void add (const std::string& name, Flag flag, const Help& help)
  {
    flag.help = help;
    flags_[name] = std::move (flag);
    section ().entries.push_back ({name, "", false});
  }
  /** \a first_prefix (already \a indent wide) starts the first line; words wrap at \a width;
    * a '\\n' in \a text starts a new line. */
  static void wrap (std::ostream& out, const std::string& first_prefix, const std::string& text, std::size_t indent,
                    std::size_t width)
  {
    std::string line = first_prefix.empty () ? std::string (indent, ' ') : first_prefix;
    bool line_empty = true;
    std::size_t i = 0;
    while (i <= text.size ())
    {
      const std::size_t end = text.find_first_of (" \n", i);
      const std::string word = text.substr (i, end == std::string::npos ? std::string::npos : end - i);
      if (!word.empty ())
      {
        if (!line_empty && line.size () + 1 + word.size () > width)
        {
          out << line << "\n";
          line = std::string (indent, ' ');
          line_empty = true;
        }
        line += (line_empty ? "" : " ") + word;
        line_empty = false;
      }
      if (end == std::string::npos)
        break;
      if (text[end] == '\n')
      {
        out << line << "\n";
        line = std::string (indent, ' ');
        line_empty = true;
      }
      i = end + 1;
    }
    out << (line_empty ? line.substr (0, line.find_last_not_of (' ') + 1) : line) << "\n";
  }

  std::map<std::string, Flag> flags_;
  std::vector<Section> sections_;
  std::string group_;
  std::set<std::string> given_;
  bool help_ = false;
};

/** \brief The main() of every tool: \a run (), and any exception that leaves it as one line
  * "NAME: error: WHAT" on stderr and the exit code \a failure_code () (1 unless a tool says
  * otherwise, e.g. 130 after SIGINT). */
template <typename Run, typename FailureCode>
int guardedMain (const char* name, const Run& run, const FailureCode& failure_code)
{
  try
  {
    return run ();
  }
  catch (const std::exception& e)
  {
    std::cerr << name << ": error: " << e.what () << std::endl;
  }
  catch (...)
  {
    std::cerr << name << ": error: unknown exception" << std::endl;
  }
  return failure_code ();
}

template <typename Run>
int guardedMain (const char* name, const Run& run)
{
  return guardedMain (name, run, [] { return 1; });
}

} // namespace tools
} // namespace pcl_ext
