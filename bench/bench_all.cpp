// SPDX-License-Identifier: BSD-3-Clause
// bench_all: sample the benchmark inputs, run every method on every input as its own child process
// (fork + exec, wait4 for peak RSS and CPU time, steady_clock for wall time), then score each mesh
// against its ground truth (mesh_metrics.h) and print one markdown table.
//
// Order matters for the memory figures: Linux reports a child's ru_maxrss as at least the resident
// size of the forked copy of the parent, so every child is started while this process is still
// small (before any ground-truth mesh or metric structure is loaded).

#include "cli_args.h"
#include "readme_markers.h"

#include <pcl_ext/geometry/mesh_metrics.h>

#include <pcl_ext/io/mesh_io.h>

#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using pcl_ext::numerics::GroundTruth;
using pcl_ext::numerics::MeshMetrics;

/** One benchmark condition (doc/QUALITY.md "Inputs"). Same sampler seed for all, so e.g. "noisy"
  * perturbs exactly the points of "clean". */
constexpr std::uint32_t kSampleSeed = 1;

struct InputSpec
{
  std::string name;
  std::string shape;        ///< ground-truth file <data>/<shape>.off
  std::size_t points;       ///< drawn before holes are cut
  std::size_t quick_points; ///< the same with -quick
  double noise;             ///< fraction of the diagonal
  double normal_noise;      ///< degrees
  int holes;
  bool normals;
  std::string description;
  double outliers = 0.0;    ///< fraction of the kept points, uniform in the enlarged box
  std::string variant = ""; ///< corpus variant name ("" for the bunny table)
  std::uint32_t seed = kSampleSeed; ///< sample_mesh's seed (-seeds draws others)
};

const std::vector<InputSpec> kInputs = {
  {"clean", "bunny00", 50000, 10000, 0.0, 0.0, 0, true, "bunny, 50 000 points with exact face normals"},
  {"noisy", "bunny00", 50000, 10000, 0.005, 15.0, 0, true,
   "bunny, 50 000 points, Gaussian noise sigma = 0.5 % of the diagonal (along random directions), "
   "normals tilted uniformly within a 15 degree cap"},
  {"holes", "bunny00", 50000, 10000, 0.0, 0.0, 6, true,
   "bunny, 50 000 points drawn, then six holes of radius 6 % of the diagonal cut out"},
  {"sparse", "bunny00", 3000, 1000, 0.0, 0.0, 0, true, "bunny, 3 000 points with normals"},
  {"nonormals", "bunny00", 50000, 10000, 0.0, 0.0, 0, false, "bunny, 50 000 points, no normals (pcl::PointXYZ)"},
  {"elephant", "elephant", 50000, 10000, 0.0, 0.0, 0, true, "elephant (genus 3), 50 000 points with normals"},
};

/** The validation corpus (-corpus): every ground-truth mesh of the data directory
  * (../shared/data/README.md) in every variant below. */
const char* const kCorpusShapes[] = {"bunny00", "elephant", "fandisk", "blobby", "hand", "dino",
                                     "bear", "homer", "triceratops", "retinal", "eight", "knot1",
                                     "rotor", "anchor_dense", "couplingdown", "turbine"};

std::string
corpusShapeList ()
{
  std::string out;
  for (const char* shape : kCorpusShapes)
    out += (out.empty () ? "" : ", ") + std::string (shape);
  return out;
}

/** Variants of the corpus: sample_mesh settings per variant (50 000 points, 4 000 sparse). With
  * \a seeds every input is drawn once per seed, named SHAPE-VARIANT-sSEED. */
std::vector<InputSpec>
corpusInputs (const std::vector<std::string>& shapes, const std::vector<std::string>& variants,
              const std::vector<int>& seeds = {})
{
  struct Variant
  {
    const char* name;
    std::size_t points, quick_points;
    double noise, normal_noise, outliers;
    int holes;
    bool normals;
    const char* description;
    bool in_corpus = true; ///< false: only when named in -variants (the scaling run)
  };
  static const Variant kVariants[] = {
    {"clean", 50000, 10000, 0.0, 0.0, 0.0, 0, true, "50 000 points, exact face normals"},
    {"noise", 50000, 10000, 0.005, 15.0, 0.0, 0, true, "50 000 points, noise sigma 0.5 % of the diagonal, normals within 15 degrees"},
    {"holes", 50000, 10000, 0.0, 0.0, 0.0, 6, true, "50 000 points drawn, six holes of radius 6 % of the diagonal"},
    {"sparse", 4000, 2000, 0.0, 0.0, 0.0, 0, true, "4 000 points with normals"},
    {"outliers", 50000, 10000, 0.0, 0.0, 0.02, 0, true,
     "50 000 points plus 2 % outliers uniform in the box enlarged by 10 % per side (random normals)"},
    {"nonormals", 50000, 10000, 0.0, 0.0, 0.0, 0, false, "50 000 points, no normals"},
    // The scaling run (issue 21): the same surface sampled ever more densely, with normals.
    {"n10k", 10000, 2000, 0.0, 0.0, 0.0, 0, true, "10 000 points with normals (scaling)", false},
    {"n100k", 100000, 10000, 0.0, 0.0, 0.0, 0, true, "100 000 points with normals (scaling)", false},
    {"n1m", 1000000, 20000, 0.0, 0.0, 0.0, 0, true, "1 000 000 points with normals (scaling)", false},
    // Issue 21's sparse target: 3 000 points (with -seeds: several draws of them).
    {"n3k", 3000, 1000, 0.0, 0.0, 0.0, 0, true, "3 000 points with normals (sparse target)", false},
  };
  std::vector<InputSpec> out;
  for (const char* shape : kCorpusShapes)
  {
    if (!shapes.empty () && std::find (shapes.begin (), shapes.end (), shape) == shapes.end ())
      continue;
    for (const Variant& v : kVariants)
    {
      if (variants.empty () ? !v.in_corpus : std::find (variants.begin (), variants.end (), v.name) == variants.end ())
        continue;
      InputSpec in{std::string (shape) + "-" + v.name, shape, v.points, v.quick_points, v.noise, v.normal_noise,
                   v.holes, v.normals, std::string (shape) + ": " + v.description, v.outliers, v.name};
      if (seeds.empty ())
        out.push_back (in);
      for (const int seed : seeds)
      {
        InputSpec drawn = in;
        drawn.name += "-s" + std::to_string (seed);
        drawn.description += " (seed " + std::to_string (seed) + ")";
        drawn.seed = static_cast<std::uint32_t> (seed);
        out.push_back (drawn);
      }
    }
  }
  return out;
}

struct MethodInfo
{
  std::string name;
  bool needs_normals = true;
  bool follows_resolution = false;
  std::string description;
  std::string label;   ///< name in the table: name, or name@resolution in a sweep
  int resolution = -1; ///< passed as -resolution when follows_resolution
  bool external = false; ///< Screened Poisson's own binary (PoissonRecon), not a bench_run method
};

struct Options
{
  std::vector<std::string> inputs, methods; // empty: all
  std::vector<int> resolutions;             // empty: 256, or 128 with -quick
  bool quick = false;
  std::size_t samples = 0;                  // 0: MetricParameters default
  double timeout = 3600.0;
  std::string data_dir = PCL_EXT_BENCH_DATA_DIR;
  std::string tmp_dir = std::string (PCL_EXT_BENCH_RESULTS_DIR) + "/tmp";
  std::string output;                       // "": results/latest.md, or tmp/quick.md with -quick
  std::string bench_run = PCL_EXT_BENCH_RUN;
  std::string sample_mesh = PCL_EXT_SAMPLE_MESH;
  bool corpus = false;                      // -corpus: every shape x every variant
  std::vector<std::string> shapes, variants; // subsets of the corpus (empty: all)
  std::vector<int> seeds;                   // -seeds: each corpus input drawn with each (empty: kSampleSeed)
  std::string spr;                          // PoissonRecon binary ("": $PCL_EXT_SPR or the default build path)
  int spr_depth = 8;                        // its --depth (10 for the 10^6-point scaling inputs)
  int winding_steps = -1;                   // levelset: passed as -winding_steps (a sweep), -1 = default
  bool winding_coarse = false;              // levelset: passed as -winding_coarse 1 (a sweep)
  int tv_fine_iterations = -1;              // tvspline*: passed as -tv_fine_iterations (a sweep), -1 = default
  std::string readme;                       // -readme FILE: the summary written between its markers
};

/** Where ../shared/peers/build_spr.sh puts the PoissonRecon binary by default. */
std::string
defaultSprPath ()
{
  if (const char* env = std::getenv ("PCL_EXT_SPR"))
    return env;
  std::string cache;
  if (const char* x = std::getenv ("XDG_CACHE_HOME"))
    cache = x;
  else if (const char* home = std::getenv ("HOME"))
    cache = std::string (home) + "/.cache";
  return cache + "/pcl_ext_peers/PoissonRecon-18.75/Bin/Linux/PoissonRecon";
}

/** What wait4 and the clock said about one child. */
struct ChildResult
{
  bool started = false;
  bool timed_out = false;
  int status = 0;
  double wall = 0.0, user = 0.0, sys = 0.0;
  long maxrss_kb = 0;
  double load_before = 0.0; ///< 1-minute load average when the child started

  bool exitedOk () const { return started && !timed_out && WIFEXITED (status) && WEXITSTATUS (status) == 0; }
  std::string describe () const
  {
    if (!started)
      return "could not start";
    if (timed_out)
      return "timeout";
    if (WIFSIGNALED (status))
      return std::string ("killed by signal ") + std::to_string (WTERMSIG (status)) + " (" +
             strsignal (WTERMSIG (status)) + ")";
    return "exit code " + std::to_string (WEXITSTATUS (status));
  }
};

/** Run \a args (args[0] is the executable path) with stdout+stderr appended to \a log_path. */
ChildResult
runChild (const std::vector<std::string>& args, const std::string& log_path, double timeout_seconds)
{
  ChildResult r;
  double load[1] = {0.0};
  if (getloadavg (load, 1) == 1)
    r.load_before = load[0];
  std::vector<char*> argv;
  for (const auto& a : args)
    argv.push_back (const_cast<char*> (a.c_str ()));
  argv.push_back (nullptr);
  std::fflush (stdout);
  std::fflush (stderr);
  const auto start = std::chrono::steady_clock::now ();
  const pid_t pid = fork ();
  if (pid < 0)
    return r;
  if (pid == 0)
  {
    const int fd = open (log_path.c_str (), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0)
    {
      dup2 (fd, 1);
      dup2 (fd, 2);
      close (fd);
    }
    execv (argv[0], argv.data ());
    std::fprintf (stderr, "bench_all: cannot execute %s: %s\n", argv[0], std::strerror (errno));
    _exit (127);
  }
  r.started = true;
  struct rusage ru;
  std::memset (&ru, 0, sizeof (ru));
  for (;;)
  {
    const pid_t w = wait4 (pid, &r.status, WNOHANG, &ru);
    if (w == pid)
      break;
    if (w < 0 && errno != EINTR)
    {
      r.started = false;
      return r;
    }
    const double elapsed = std::chrono::duration<double> (std::chrono::steady_clock::now () - start).count ();
    if (elapsed > timeout_seconds && !r.timed_out)
    {
      r.timed_out = true;
      kill (pid, SIGKILL);
      wait4 (pid, &r.status, 0, &ru);
      break;
    }
    std::this_thread::sleep_for (std::chrono::milliseconds (5));
  }
  r.wall = std::chrono::duration<double> (std::chrono::steady_clock::now () - start).count ();
  r.user = ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec;
  r.sys = ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
  r.maxrss_kb = ru.ru_maxrss; // kilobytes on Linux
  return r;
}

/** "bench_run: key value" lines of a log. */
std::map<std::string, std::string>
readReport (const std::string& log_path)
{
  std::map<std::string, std::string> values;
  std::ifstream in (log_path);
  std::string line;
  const std::string prefix = "bench_run: ";
  while (std::getline (in, line))
  {
    if (line.compare (0, prefix.size (), prefix) != 0)
      continue;
    const std::string rest = line.substr (prefix.size ());
    const std::size_t sp = rest.find (' ');
    values[rest.substr (0, sp)] = sp == std::string::npos ? "" : rest.substr (sp + 1);
  }
  return values;
}

std::vector<std::string>
splitList (const std::string& s)
{
  std::vector<std::string> out;
  std::stringstream ss (s);
  std::string item;
  while (std::getline (ss, item, ','))
    if (!item.empty ())
      out.push_back (item);
  return out;
}

bool
contains (const std::vector<std::string>& v, const std::string& s)
{
  return std::find (v.begin (), v.end (), s) != v.end ();
}

bool
fileExists (const std::string& path)
{
  struct stat st;
  return stat (path.c_str (), &st) == 0;
}

bool
makeDirectories (const std::string& path)
{
  std::string partial;
  std::stringstream ss (path);
  std::string part;
  if (!path.empty () && path[0] == '/')
    partial = "/";
  while (std::getline (ss, part, '/'))
  {
    if (part.empty ())
      continue;
    partial += part + "/";
    if (mkdir (partial.c_str (), 0755) != 0 && errno != EEXIST)
      return false;
  }
  return true;
}

std::string
format (const char* fmt, double v)
{
  char buf[64];
  std::snprintf (buf, sizeof (buf), fmt, v);
  return buf;
}

/** First line printed by \a cmd ("" on failure). */
std::string
commandOutput (const std::string& cmd)
{
  std::string out;
  if (FILE* pipe = popen (cmd.c_str (), "r"))
  {
    char line[512];
    if (std::fgets (line, sizeof (line), pipe))
      out = line;
    pclose (pipe);
  }
  while (!out.empty () && (out.back () == '\n' || out.back () == '\r'))
    out.pop_back ();
  return out;
}

/** Commit of the source tree the binaries were built from, "+ uncommitted changes" if dirty. */
std::string
sourceRevision ()
{
  const std::string src = std::string (PCL_EXT_BENCH_RESULTS_DIR) + "/../..";
  const std::string head = commandOutput ("git -C '" + src + "' rev-parse --short HEAD 2>/dev/null");
  if (head.empty ())
    return "unknown revision";
  const std::string dirty =
    commandOutput ("git -C '" + src + "' status --porcelain --untracked-files=no 2>/dev/null | head -1");
  return "commit " + head + (dirty.empty () ? "" : " + uncommitted changes");
}

/** Method table of bench_run (-list), the single source of truth. */
bool
listMethods (const std::string& bench_run, std::vector<MethodInfo>& methods, std::string& error)
{
  const std::string cmd = "'" + bench_run + "' -list";
  FILE* pipe = popen (cmd.c_str (), "r");
  if (!pipe)
  {
    error = "cannot run " + cmd;
    return false;
  }
  char line[1024];
  while (std::fgets (line, sizeof (line), pipe))
  {
    std::istringstream ls (line);
    MethodInfo m;
    int nn = 1, fr = 0;
    if (!(ls >> m.name >> nn >> fr))
      continue;
    std::getline (ls, m.description);
    if (!m.description.empty () && m.description[0] == ' ')
      m.description.erase (0, 1);
    m.needs_normals = nn != 0;
    m.follows_resolution = fr != 0;
    methods.push_back (m);
  }
  const int status = pclose (pipe);
  if (status != 0 || methods.empty ())
  {
    error = cmd + " failed";
    return false;
  }
  return true;
}

void
printHelp (const std::string& argv0, const pcl_ext::tools::ArgParser& parser)
{
  parser.printHelpPage ("Usage: " + argv0 + " [options]\n\n"
                        "Generates the inputs, runs every method on every input in its own process and prints a\n"
                        "markdown table of cost and quality (bench/README.md, doc/QUALITY.md).\n",
                        "");
}

bool
parseOptions (int argc, char** argv, Options& o)
{
  using pcl_ext::tools::parseInteger;
  pcl_ext::tools::ArgParser parser;
  const auto list = [] (std::vector<std::string>& target) {
    return [&target] (const std::string& v) { target = splitList (v); return true; };
  };
  parser.addCustom ("-inputs", list (o.inputs), "a comma-separated list",
                    {"a,b", "subset of: clean,noisy,holes,sparse,nonormals,elephant (default all); with -corpus, "
                            "names SHAPE-VARIANT"});
  parser.addSwitch ("-corpus", o.corpus,
                    "the validation corpus: every shape x every variant (clean, noise, holes, sparse, outliers, "
                    "nonormals); default methods levelset,tvspline,poisson,spr,spr_omp (spr_omp when the peer is built); adds per-method topology/accuracy "
                    "tables against Screened Poisson");
  parser.addCustom ("-shapes", list (o.shapes), "a comma-separated list",
                    {"a,b", "subset of the corpus shapes (" + corpusShapeList () + ")"});
  parser.addCustom ("-variants", list (o.variants), "a comma-separated list",
                    {"a,b", "subset of the corpus variants; n10k, n100k, n1m (10^4 - 10^6 points with normals, "
                            "the scaling run) only when named"});
  parser.addString ("-spr", o.spr,
                    {"PATH", "Screened Poisson binary (PoissonRecon 18.75; default $PCL_EXT_SPR or the path "
                             "../shared/peers/build_spr.sh prints); run as --depth 8 --parallel 2 (spr) and "
                             "--parallel 0 (spr_omp, OpenMP), 'not available' in the table when missing"});
  parser.addIntInRange ("-spr_depth", o.spr_depth, 4, 14, "an integer in [4, 14]",
                        {"D", "Screened Poisson's --depth (default 8)"});
  parser.addIntInRange ("-winding_steps", o.winding_steps, 1, 1000, "an integer in [1, 1000]",
                        {"W", "levelset: coarsest-level steps after the winding number (a sweep of the default "
                              "max_steps_coarse_winding; rows keep the name levelset)"});
  parser.addSwitch ("-winding_coarse", o.winding_coarse,
                    "levelset: the winding number on the coarsest level, then every level (winding_finest = "
                    "false: the runner-up of that default)");
  parser.addIntInRange ("-tv_fine_iterations", o.tv_fine_iterations, 1, 1000, "an integer in [1, 1000]",
                        {"I", "tvspline, tvspline_uniform: split Bregman iterations of every finer level (a sweep "
                              "of the default iterations_fine; rows keep the method's name)"});
  parser.addCustom ("-methods", list (o.methods), "a comma-separated list",
                    {"a,b", "subset of the methods of 'bench_run -list' (default all); name@R runs that method at "
                            "resolution R, labelled name@R (tvspline@48,tvspline@64: a sweep)"});
  // A comma-separated list of integers in [lo, hi] appended to target.
  const auto intList = [] (std::vector<int>& target, long long lo, long long hi) {
    return [&target, lo, hi] (const std::string& v) {
      const std::vector<std::string> items = splitList (v);
      for (const std::string& item : items)
      {
        long long x = 0;
        if (!parseInteger (item, lo, hi, x))
          return false;
        target.push_back (static_cast<int> (x));
      }
      return !items.empty ();
    };
  };
  parser.addCustom ("-resolution", intList (o.resolutions, 1, 1 << 20), "positive integers, comma-separated",
                    {"N[,N...]", "for the methods that follow it (levelset), default none: automatic (128 with -quick); a list "
                                 "(64,128,256,512) runs each such method at each, labelled name@N"});
  parser.addCustom ("-seeds", intList (o.seeds, 0, 2147483647LL), "non-negative integers, comma-separated",
                    {"S[,S...]", "with -corpus: draw every input once per seed (named SHAPE-VARIANT-sS; default one draw, "
                                 "seed 1), e.g. -shapes bunny00 -variants n3k -seeds 2,3,4,5,6"});
  parser.addSwitch ("-quick", o.quick, "smoke run: 10 000 points (1 000 sparse), resolution 128, 1e5 metric samples");
  int samples = 0;
  parser.addIntInRange ("-samples", samples, 1, 1 << 20, "a positive integer",
                        {"N", "metric samples per side (default 200 000; doc/QUALITY.md asks >= 1e5)"});
  parser.addCustom ("-timeout", [&o] (const std::string& v) {
    return pcl_ext::tools::parseDouble (v, o.timeout) && o.timeout > 0.0;
  }, "a positive number of seconds",
                    {"S", "seconds per reconstruction before it is killed (default 3600)"});
  parser.addString ("-data", o.data_dir, {"DIR", "ground-truth directory (default " + o.data_dir + ")"});
  parser.addString ("-tmp", o.tmp_dir, {"DIR", "inputs, meshes and logs (default " + o.tmp_dir + ")"});
  parser.addString ("-readme", o.readme,
                    {"FILE", "also write the summary between FILE's markers (<!-- CORPUS:BEGIN --> ... <!-- "
                             "CORPUS:END --> with -corpus, else <!-- BENCHMARK:BEGIN/END -->)"});
  parser.addString ("-o", o.output, {"FILE", "table file (default bench/results/latest.md; with -quick <tmp>/quick.md)"});
  parser.addString ("-bench_run", o.bench_run, {"PATH", "the bench_run binary (default the one built beside this)"});
  parser.addString ("-sample_mesh", o.sample_mesh,
                    {"PATH", "the sample_mesh binary (default the one built beside this)"});
  std::vector<std::string> positionals;
  std::string error;
  if (!parser.parse (argc, argv, positionals, error))
  {
    std::fprintf (stderr, "bench_all: %s\n", error.c_str ());
    return false;
  }
  if (parser.help ())
  {
    printHelp (argv[0], parser);
    std::exit (0);
  }
  if (samples > 0)
    o.samples = static_cast<std::size_t> (samples);
  if (!positionals.empty ())
  {
    std::fprintf (stderr, "bench_all: unexpected argument '%s' (see -h)\n", positionals[0].c_str ());
    return false;
  }
  for (const auto& name : o.shapes)
    if (std::none_of (std::begin (kCorpusShapes), std::end (kCorpusShapes), [&name] (const char* c) { return name == c; }))
    {
      std::fprintf (stderr, "bench_all: unknown shape '%s' (see -h)\n", name.c_str ());
      return false;
    }
  if ((!o.shapes.empty () || !o.variants.empty () || !o.seeds.empty ()) && !o.corpus)
  {
    std::fprintf (stderr, "bench_all: -shapes, -variants and -seeds need -corpus\n");
    return false;
  }
  const std::vector<InputSpec> all_inputs = o.corpus ? corpusInputs (o.shapes, o.variants, o.seeds) : kInputs;
  if (all_inputs.empty ())
  {
    std::fprintf (stderr, "bench_all: no input selected (unknown variant? see -h)\n");
    return false;
  }
  for (const auto& name : o.inputs)
  {
    bool known = false;
    for (const auto& in : all_inputs)
      known = known || name == in.name;
    if (!known)
    {
      std::fprintf (stderr, "bench_all: unknown input '%s' (see -h)\n", name.c_str ());
      return false;
    }
  }
  return true;
}

/** One cell of the table: a method on an input. */
struct Run
{
  const InputSpec* input = nullptr;
  const MethodInfo* method = nullptr;
  std::string mesh_path, log_path;
  bool not_applicable = false;
  ChildResult child;
  std::map<std::string, std::string> report;
  std::string failure; ///< non-empty: no mesh to score
  bool unavailable = false; ///< the method's binary is missing (Screened Poisson not built)
  MeshMetrics metrics;
};

std::string
cell (bool have, const std::string& text)
{
  return have ? text : "–";
}

/** What the method said about the input: outliers dropped, how the inside was found. */
std::string
runNotes (const Run& run)
{
  std::string notes;
  auto value = [&run] (const char* key) { return std::atof (run.report.at (key).c_str ()); };
  if (run.report.count ("outliers_removed") && value ("outliers_removed") > 0)
    notes += "outliers " + format ("%.0f", value ("outliers_removed"));
  if (run.report.count ("winding_number"))
    notes += std::string (notes.empty () ? "" : ", ") +
             (value ("winding_number") > 0 ? "winding" : "closing " + format ("%.0f", value ("closing_radius")));
  if (run.report.count ("initial_components") && value ("initial_components") > 0)
  {
    notes += ", initial surface " + format ("%.0f", value ("initial_components")) + " component(s)";
    if (run.report.count ("initial_euler"))
      notes += " chi " + format ("%.0f", value ("initial_euler"));
  }
  if (run.report.count ("simple_retry") && value ("simple_retry") > 0)
    notes += ", simple-erosion retry";
  if (run.report.count ("restored_walls") && value ("restored_walls") > 0)
    notes += ", " + format ("%.0f", value ("restored_walls")) + " punched wall(s) restored (" +
             format ("%.0f", value ("restored_wall_voxels")) + " voxels)";
  if (run.report.count ("raised_resolution") && value ("raised_resolution") > 0)
    notes += ", resolution raised for thin parts to " + format ("%.0f", value ("raised_resolution"));
  if (run.report.count ("normals_estimated") && value ("normals_estimated") > 0)
    notes += ", normals oriented by a field";
  if (run.report.count ("smoothed") && value ("smoothed") > 0)
    notes += ", smoothed (noise " + format ("%.2f", value ("noise_ratio")) + " spacings)";
  if (run.report.count ("unsmoothed_retry") && value ("unsmoothed_retry") > 0)
    notes += ", unsmoothed retry";
  if (run.report.count ("kept_voxels") && value ("kept_voxels") > 0)
    notes += ", kept " + format ("%.0f", value ("kept_voxels")) + " voxels";
  if (run.report.count ("refined_resolution") && value ("refined_resolution") > 0)
    notes += ", refined to " + format ("%.0f", value ("refined_resolution")) + " around " +
             format ("%.0f", value ("refine_samples")) + " samples (" +
             format ("%.0f", value ("refine_added_voxels")) + " voxels added, " + format ("%.1f", value ("phase_refine_seconds")) + " s)";
  if (run.report.count ("unjoined_voxels") && value ("unjoined_voxels") > 0)
    notes += ", " + format ("%.0f", value ("unjoined_voxels")) + " joining growth(s) refused";
  if (run.report.count ("unsupported_components") && value ("unsupported_components") > 0)
    notes += std::string (notes.empty () ? "" : ", ") + "sheets " + format ("%.0f", value ("unsupported_components"));
  if (run.report.count ("thin_cavities") && value ("thin_cavities") > 0)
    notes += std::string (notes.empty () ? "" : ", ") + "cavities filled " + format ("%.0f", value ("thin_cavities"));
  if (run.report.count ("restored_lost_samples") && value ("restored_lost_samples") > 0)
    notes += std::string (notes.empty () ? "" : ", ") + "lip samples restored " + format ("%.0f", value ("restored_lost_samples"));
  if (run.report.count ("handles_cut") && value ("handles_cut") > 0)
    notes += std::string (notes.empty () ? "" : ", ") + "handles cut " + format ("%.0f", value ("handles_cut"));
  if (run.report.count ("resolution") && value ("resolution") > 0)
  {
    notes += std::string (notes.empty () ? "" : ", ") + "res " + format ("%.0f", value ("resolution"));
    if (run.report.count ("resolution_feature_cells") && value ("resolution_feature_cells") > 0)
      notes += " (feature " + format ("%.1f", value ("resolution_feature_cells")) + " cells)";
    if (run.report.count ("refined_samples") && run.report.count ("refined_active"))
      notes += ", refined around " + format ("%.0f", value ("refined_samples")) + " samples (" +
               format ("%.1f", 100.0 * value ("refined_active")) + " % of the cells)";
  }
  // Points the mesh passes by (within 3 of its voxels), when not nearly all.
  if (run.report.count ("sample_coverage") && value ("sample_coverage") > 0 && value ("sample_coverage") < 0.995)
    notes += ", covers " + format ("%.1f", 100.0 * value ("sample_coverage")) + " % of the points";
  // The class's memory estimate beside what the run added to the process (peak - before), MB.
  if (run.report.count ("memory_estimate_mb") && run.report.count ("memory_before_mb") && value ("memory_estimate_mb") > 0 &&
      run.child.maxrss_kb > 0)
    notes += ", mem est " + format ("%.0f", value ("memory_estimate_mb")) + " / run " +
             format ("%.0f", run.child.maxrss_kb * 1024.0 / 1e6 - value ("memory_before_mb")) + " MB";
  return notes;
}

/** A mesh has the right topology: watertight, manifold, the ground truth's components and χ. */
bool
correctTopology (const Run& run, const MeshMetrics& truth)
{
  if (!run.failure.empty () || !run.metrics.valid)
    return false;
  const auto& t = run.metrics.topology;
  return t.boundary_edges == 0 && t.non_manifold_edges == 0 && t.components == truth.topology.components &&
         t.euler == truth.topology.euler;
}

double
median (std::vector<double> v)
{
  if (v.empty ())
    return std::nan ("");
  std::sort (v.begin (), v.end ());
  const std::size_t n = v.size ();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/** The validation-corpus report: a summary per method, the correct count per variant, then one
  * table per method, each against Screened Poisson (spr) on the same input. */
std::string
corpusTables (const std::vector<Run>& runs, const std::vector<MethodInfo>& methods,
              const std::map<std::string, MeshMetrics>& truths)
{
  std::ostringstream md;
  auto peerOf = [&runs] (const Run& run, const char* name) -> const Run* {
    for (const Run& p : runs)
      if (p.input == run.input && p.method->name == name && !p.not_applicable && p.failure.empty () && p.metrics.valid)
        return &p;
    return nullptr;
  };
  std::vector<std::string> variants;
  for (const Run& run : runs)
    if (!contains (variants, run.input->variant))
      variants.push_back (run.input->variant);

  md << "## Validation corpus: summary\n\n"
     << "*Correct* = watertight (no boundary edge), no non-manifold edge, the ground truth's number of "
        "components and Euler characteristic. Ratios are against Screened Poisson d8 (spr) on the same input, "
        "over the inputs where both produced a mesh; time and memory ratios over the 50 000-point inputs "
        "(all variants but sparse) of the whole process.\n\n";
  md << "| method | correct | of inputs run | median Chamfer / spr | worst Chamfer / spr | inputs > 2x spr | "
        "min F@1% | inputs F@1% < 0.95 | median time / spr | max time / spr | median mem / spr | max mem / spr | "
        "median time / spr_omp | median mem / spr_omp |\n"
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const MethodInfo& m : methods)
  {
    int correct = 0, applicable = 0, above2 = 0, below_f = 0;
    std::vector<double> chamfer_ratio, time_ratio, mem_ratio, omp_time_ratio, omp_mem_ratio;
    double worst = 0.0, min_f = 2.0;
    std::string worst_input, min_f_input;
    for (const Run& run : runs)
    {
      if (run.method != &m || run.not_applicable || run.unavailable)
        continue;
      ++applicable;
      const MeshMetrics& truth = truths.at (run.input->shape);
      correct += correctTopology (run, truth) ? 1 : 0;
      const double f1 = run.metrics.valid && run.metrics.fscore.size () > 2 ? run.metrics.fscore[2] : 0.0;
      if (f1 < min_f)
      {
        min_f = f1;
        min_f_input = run.input->name;
      }
      below_f += f1 < 0.95 ? 1 : 0;
      const Run* spr = peerOf (run, "spr");
      if (spr && run.metrics.valid && run.failure.empty ())
      {
        const double r = run.metrics.chamfer_l1 / spr->metrics.chamfer_l1;
        chamfer_ratio.push_back (r);
        above2 += r > 2.0 ? 1 : 0;
        if (r > worst)
        {
          worst = r;
          worst_input = run.input->name;
        }
      }
      if (spr && run.child.exitedOk () && run.input->variant != "sparse")
      {
        time_ratio.push_back (run.child.wall / spr->child.wall);
        mem_ratio.push_back (run.child.maxrss_kb / double (spr->child.maxrss_kb));
      }
      const Run* omp = peerOf (run, "spr_omp");
      if (omp && run.child.exitedOk () && run.input->variant != "sparse")
      {
        omp_time_ratio.push_back (run.child.wall / omp->child.wall);
        omp_mem_ratio.push_back (run.child.maxrss_kb / double (omp->child.maxrss_kb));
      }
    }
    if (applicable == 0)
    {
      md << "| " << m.label << " | not available or not applicable | | | | | | | | | | | | |\n";
      continue;
    }
    const double max_t = time_ratio.empty () ? std::nan ("") : *std::max_element (time_ratio.begin (), time_ratio.end ());
    const double max_m = mem_ratio.empty () ? std::nan ("") : *std::max_element (mem_ratio.begin (), mem_ratio.end ());
    md << "| " << m.label << " | " << correct << " | " << applicable << " | "
       << (chamfer_ratio.empty () ? "–" : format ("%.2f", median (chamfer_ratio))) << " | "
       << (chamfer_ratio.empty () ? "–" : format ("%.2f", worst) + " (" + worst_input + ")") << " | " << above2 << " | "
       << format ("%.3f", min_f) << " (" << min_f_input << ") | " << below_f << " | "
       << (time_ratio.empty () ? "–" : format ("%.2f", median (time_ratio))) << " | "
       << (time_ratio.empty () ? "–" : format ("%.2f", max_t)) << " | "
       << (mem_ratio.empty () ? "–" : format ("%.2f", median (mem_ratio))) << " | "
       << (mem_ratio.empty () ? "–" : format ("%.2f", max_m)) << " | "
       << (omp_time_ratio.empty () ? "–" : format ("%.2f", median (omp_time_ratio))) << " | "
       << (omp_mem_ratio.empty () ? "–" : format ("%.2f", median (omp_mem_ratio))) << " |\n";
  }

  md << "\n### Correct topology per variant\n\n| method |";
  for (const auto& v : variants)
    md << " " << v << " |";
  md << "\n|---|";
  for (std::size_t k = 0; k < variants.size (); ++k)
    md << "---:|";
  md << "\n";
  for (const MethodInfo& m : methods)
  {
    md << "| " << m.label << " |";
    for (const auto& v : variants)
    {
      int correct = 0, applicable = 0;
      for (const Run& run : runs)
        if (run.method == &m && run.input->variant == v && !run.not_applicable && !run.unavailable)
        {
          ++applicable;
          correct += correctTopology (run, truths.at (run.input->shape)) ? 1 : 0;
        }
      md << " " << (applicable ? std::to_string (correct) + " / " + std::to_string (applicable) : std::string ("–")) << " |";
    }
    md << "\n";
  }

  for (const MethodInfo& m : methods)
  {
    md << "\n### " << m.label << "\n\n"
       << "| input | correct | components (GT) | χ (GT) | boundary edges | Chamfer ‰ | / spr | F@1% | wall s | "
          "/ spr | peak MB | / spr | notes |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
    for (const Run& run : runs)
    {
      if (run.method != &m)
        continue;
      const MeshMetrics& truth = truths.at (run.input->shape);
      md << "| " << run.input->name << " | ";
      if (run.not_applicable || run.unavailable)
      {
        md << (run.unavailable ? "not available" : "n/a (needs normals)") << " | | | | | | | | | | | |\n";
        continue;
      }
      const bool scored = run.failure.empty () && run.metrics.valid;
      const Run* spr = peerOf (run, "spr");
      const auto& t = run.metrics.topology;
      md << (correctTopology (run, truth) ? "yes" : scored ? "**no**" : "**failed**: " + run.failure) << " | "
         << (scored ? std::to_string (t.components) : "–") << " (" << truth.topology.components << ") | "
         << (scored ? std::to_string (t.euler) : "–") << " (" << truth.topology.euler << ") | "
         << (scored ? std::to_string (t.boundary_edges) : "–") << " | "
         << (scored ? format ("%.3f", 1e3 * run.metrics.chamfer_l1) : "–") << " | "
         << (scored && spr ? format ("%.2f", run.metrics.chamfer_l1 / spr->metrics.chamfer_l1) : "–") << " | "
         << (scored && run.metrics.fscore.size () > 2 ? format ("%.3f", run.metrics.fscore[2]) : "–") << " | "
         << (run.child.started ? format ("%.2f", run.child.wall) : "–") << " | "
         << (spr && run.child.exitedOk () ? format ("%.2f", run.child.wall / spr->child.wall) : "–") << " | "
         << (run.child.started ? format ("%.0f", run.child.maxrss_kb / 1024.0) : "–") << " | "
         << (spr && run.child.exitedOk () ? format ("%.2f", run.child.maxrss_kb / double (spr->child.maxrss_kb)) : "–")
         << " | " << runNotes (run) << " |\n";
    }
  }
  md << "\n## All metrics\n\n";
  return md.str ();
}

} // namespace

/** -readme: the run's summary between the README's markers (<!-- CORPUS:BEGIN/END --> for
  * -corpus, <!-- BENCHMARK:BEGIN/END --> otherwise), so that no table there is copied by hand:
  * the "Generated by" line, then the corpus summary and per-variant tables, or the main table. */
bool
writeReadmeSection (const std::string& readme, const std::string& md, bool corpus, const std::string& table_file,
                    std::string& error)
{
  auto cut = [&md] (const std::string& from, const std::string& to) -> std::string {
    const std::size_t b = md.find (from);
    if (b == std::string::npos)
      return {};
    const std::size_t e = md.find (to, b + from.size ());
    return md.substr (b, e == std::string::npos ? std::string::npos : e - b);
  };
  // The table as a link relative to the README (no machine path in the README).
  std::error_code ec;
  const std::filesystem::path rel = std::filesystem::relative (std::filesystem::absolute (table_file, ec),
                                                               std::filesystem::absolute (readme, ec).parent_path (), ec);
  const std::string shown = ec || rel.empty () ? table_file : rel.generic_string ();
  std::string content = cut ("Generated by `bench_all", "\n\n") + " Full table: [`" + shown + "`](" + shown + ").\n\n";
  if (corpus)
  {
    std::string summary = cut ("## Validation corpus: summary\n\n", "\n### ");
    const std::string per_variant = cut ("### Correct topology per variant\n\n", "\n### ");
    if (summary.empty () || per_variant.empty ())
    {
      error = "the run has no corpus summary";
      return false;
    }
    summary.erase (0, std::string ("## Validation corpus: summary\n\n").size ());
    content += summary + "\nCorrect topology per variant:\n\n" +
               per_variant.substr (std::string ("### Correct topology per variant\n\n").size ());
  }
  else
  {
    const std::string table = cut ("| input | method | status |", "\n\n");
    if (table.empty ())
    {
      error = "the run has no table";
      return false;
    }
    content += table + "\n";
  }
  std::ifstream in (readme);
  if (!in)
  {
    error = "cannot read it";
    return false;
  }
  std::stringstream text;
  text << in.rdbuf ();
  const std::string marker = corpus ? "CORPUS" : "BENCHMARK";
  std::string out;
  if (!pcl_ext::bench::replaceBetweenMarkers (text.str (), "<!-- " + marker + ":BEGIN -->", "<!-- " + marker + ":END -->",
                                              content, out, error))
    return false;
  const std::string tmp = readme + ".tmp";
  {
    std::ofstream o (tmp);
    o << out;
    o.close ();
    if (!o)
    {
      error = "cannot write " + tmp;
      std::remove (tmp.c_str ());
      return false;
    }
  }
  if (std::rename (tmp.c_str (), readme.c_str ()) != 0)
  {
    error = "cannot replace it";
    std::remove (tmp.c_str ());
    return false;
  }
  return true;
}

int
main (int argc, char** argv)
{
  pcl::console::setVerbosityLevel (pcl::console::L_ERROR);
  Options opt;
  if (!parseOptions (argc, argv, opt))
    return 1;
  if (opt.resolutions.empty ())
    opt.resolutions.push_back (opt.quick ? 128 : 0); // 0: the methods' automatic resolution
  pcl_ext::numerics::MetricParameters metric_params;
  if (opt.samples > 0)
    metric_params.samples = opt.samples;
  else if (opt.quick)
    metric_params.samples = 100000;
  if (opt.output.empty ())
    opt.output = opt.quick ? opt.tmp_dir + "/quick.md" : std::string (PCL_EXT_BENCH_RESULTS_DIR) + "/latest.md";
  if (!makeDirectories (opt.tmp_dir))
  {
    std::fprintf (stderr, "bench_all: cannot create %s\n", opt.tmp_dir.c_str ());
    return 1;
  }

  std::vector<MethodInfo> all_methods, methods;
  std::string error;
  if (!listMethods (opt.bench_run, all_methods, error))
  {
    std::fprintf (stderr, "bench_all: %s\n", error.c_str ());
    return 1;
  }
  // Screened Poisson: its own binary, one process per input like the others.
  if (opt.spr.empty ())
    opt.spr = defaultSprPath ();
  const bool spr_available = access (opt.spr.c_str (), X_OK) == 0;
  {
    MethodInfo spr;
    spr.name = "spr";
    spr.needs_normals = true;
    spr.external = true;
    spr.description = "Screened Poisson (PoissonRecon 18.75, Kazhdan & Hoppe 2013), --depth " +
                      std::to_string (opt.spr_depth) + " --parallel 2 (no threads), defaults otherwise (" + opt.spr + ")";
    all_methods.push_back (spr);
    // The same on both cores (its default, OpenMP): the ratio that counts on a quiet machine.
    spr.name = "spr_omp";
    spr.description = "Screened Poisson as spr but --parallel 0 (OpenMP, every core)";
    all_methods.push_back (spr);
  }
  if (opt.methods.empty () && opt.corpus)
  {
    opt.methods = {"levelset", "tvspline", "poisson", "spr"};
    // Screened Poisson in both modes (issue 22: the ratio that counts is on both cores).
    if (std::any_of (all_methods.begin (), all_methods.end (), [] (const MethodInfo& m) { return m.name == "spr_omp"; }))
      opt.methods.push_back ("spr_omp");
  }
  // "name@R" in -methods: that method at resolution R (passed as -resolution), labelled name@R;
  // a sweep of a method that does not follow -resolution (tvspline@32,tvspline@64).
  std::vector<std::pair<std::string, int>> pinned;
  for (auto& name : opt.methods)
  {
    const std::size_t at = name.find ('@');
    if (at == std::string::npos)
      continue;
    char* end = nullptr;
    const long r = std::strtol (name.c_str () + at + 1, &end, 10);
    if (end == name.c_str () + at + 1 || *end != '\0' || r <= 0 || r > 4096)
    {
      std::fprintf (stderr, "bench_all: '%s': the resolution after @ must be a positive integer\n", name.c_str ());
      return 1;
    }
    pinned.emplace_back (name.substr (0, at), static_cast<int> (r));
    name = name.substr (0, at);
  }
  for (const auto& name : opt.methods)
    if (std::none_of (all_methods.begin (), all_methods.end (), [&] (const MethodInfo& m) { return m.name == name; }))
    {
      std::fprintf (stderr, "bench_all: method '%s' is not in this bench_run (has:", name.c_str ());
      for (const auto& m : all_methods)
        std::fprintf (stderr, " %s", m.name.c_str ());
      std::fprintf (stderr, ")\n");
      return 1;
    }
  for (const auto& m : all_methods)
    if (opt.methods.empty () || contains (opt.methods, m.name))
    {
      bool was_pinned = false;
      for (const auto& p : pinned)
        if (p.first == m.name && !m.external)
        {
          MethodInfo at = m;
          at.resolution = p.second;
          at.label = m.name + "@" + std::to_string (p.second);
          if (std::none_of (methods.begin (), methods.end (), [&] (const MethodInfo& x) { return x.label == at.label; }))
            methods.push_back (at);
          was_pinned = true;
        }
      if (was_pinned)
        continue;
      if (!m.follows_resolution)
      {
        MethodInfo fixed = m;
        fixed.label = m.name;
        methods.push_back (fixed);
        continue;
      }
      for (int r : opt.resolutions)
      {
        MethodInfo at = m;
        at.resolution = r;
        at.label = opt.resolutions.size () > 1 ? m.name + "@" + std::to_string (r) : m.name;
        methods.push_back (at);
      }
    }
  const std::vector<InputSpec> all_inputs = opt.corpus ? corpusInputs (opt.shapes, opt.variants, opt.seeds) : kInputs;
  const bool run_spr = spr_available && std::any_of (methods.begin (), methods.end (), [] (const MethodInfo& m) { return m.external; });
  if (!spr_available && std::any_of (methods.begin (), methods.end (), [] (const MethodInfo& m) { return m.external; }))
    std::fprintf (stderr, "bench_all: Screened Poisson not available (%s is not executable; build it with "
                          "../shared/peers/build_spr.sh or pass -spr PATH)\n", opt.spr.c_str ());
  std::vector<const InputSpec*> inputs;
  for (const auto& in : all_inputs)
    if (opt.inputs.empty () || contains (opt.inputs, in.name))
      inputs.push_back (&in);

  const auto t_start = std::chrono::steady_clock::now ();
  const std::time_t started_at = std::time (nullptr);
  const std::string revision = sourceRevision (); // of the tree at the start (others may commit meanwhile)

  // Floor of the memory figure: a bench_run that loads its libraries and exits.
  const ChildResult floor = runChild ({opt.bench_run, "-list"}, opt.tmp_dir + "/floor.log", 60.0);

  // ---- 1. inputs ----
  std::map<std::string, std::string> input_path;
  std::map<std::string, std::size_t> input_points;
  std::map<std::string, std::string> input_ply;
  for (const InputSpec* in : inputs)
  {
    const std::string off = opt.data_dir + "/" + in->shape + ".off";
    const std::string pcd = opt.tmp_dir + "/" + in->name + (opt.quick ? "-quick" : "") + ".pcd";
    const std::size_t n = opt.quick ? in->quick_points : in->points;
    std::vector<std::string> args = {opt.sample_mesh, off, pcd, "-n", std::to_string (n), "-seed",
                                     std::to_string (in->seed)};
    if (in->noise > 0.0)
      args.insert (args.end (), {"-noise", format ("%g", in->noise)});
    if (in->normal_noise > 0.0)
      args.insert (args.end (), {"-normal_noise", format ("%g", in->normal_noise)});
    if (in->holes > 0)
      args.insert (args.end (), {"-holes", std::to_string (in->holes)});
    if (in->outliers > 0.0)
      args.insert (args.end (), {"-outliers", format ("%g", in->outliers)});
    if (!in->normals)
      args.push_back ("-no_normals");
    const std::string log = opt.tmp_dir + "/" + in->name + ".sample.log";
    std::remove (log.c_str ());
    std::remove (pcd.c_str ());
    const ChildResult r = runChild (args, log, 600.0);
    if (!r.exitedOk () || !fileExists (pcd))
    {
      std::fprintf (stderr, "bench_all: sample_mesh failed for '%s' (%s), see %s\n", in->name.c_str (),
                    r.describe ().c_str (), log.c_str ());
      return 1;
    }
    input_path[in->name] = pcd;
    if (run_spr && in->normals)
    {
      // The same points as PLY (x y z nx ny nz) for PoissonRecon: same arguments, same samples.
      std::vector<std::string> ply_args = args;
      ply_args[2] = pcd.substr (0, pcd.size () - 4) + ".ply";
      std::remove (ply_args[2].c_str ());
      const ChildResult rp = runChild (ply_args, log, 600.0);
      if (!rp.exitedOk () || !fileExists (ply_args[2]))
      {
        std::fprintf (stderr, "bench_all: sample_mesh (.ply) failed for '%s', see %s\n", in->name.c_str (), log.c_str ());
        return 1;
      }
      input_ply[in->name] = ply_args[2];
    }
    // The header is enough for the count (holes remove points); the parent stays small.
    pcl::PCLPointCloud2 header;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0, data_type = 0;
    unsigned int data_idx = 0;
    if (pcl::PCDReader ().readHeader (pcd, header, origin, orientation, version, data_type, data_idx) == 0)
      input_points[in->name] = static_cast<std::size_t> (header.width) * header.height;
    std::fprintf (stderr, "[input] %-10s %s, %zu points (%.1f s)\n", in->name.c_str (), pcd.c_str (),
                  input_points[in->name], r.wall);
  }

  // ---- 2. reconstructions, one process each, one at a time ----
  std::vector<Run> runs;
  for (const InputSpec* in : inputs)
    for (const MethodInfo& m : methods)
    {
      Run run;
      run.input = in;
      run.method = &m;
      const std::string stem = opt.tmp_dir + "/" + in->name + (opt.quick ? "-quick" : "") + "." + m.label;
      run.mesh_path = stem + ".ply";
      run.log_path = stem + ".log";
      std::remove (run.mesh_path.c_str ());
      std::remove (run.log_path.c_str ());
      if (m.needs_normals && !in->normals)
      {
        run.not_applicable = true;
        runs.push_back (run);
        continue;
      }
      if (m.external && !spr_available)
      {
        run.failure = "not available";
        run.unavailable = true;
        runs.push_back (run);
        continue;
      }
      std::vector<std::string> args = {opt.bench_run, m.name, input_path[in->name], run.mesh_path};
      if (m.external)
        args = {opt.spr, "--in", input_ply[in->name], "--out", run.mesh_path, "--depth", std::to_string (opt.spr_depth),
                "--parallel", m.name == "spr_omp" ? "0" : "2"};
      if (!m.external && m.resolution > 0)
        args.insert (args.end (), {"-resolution", std::to_string (m.resolution)});
      if (m.name == "levelset" && opt.winding_steps > 0)
        args.insert (args.end (), {"-winding_steps", std::to_string (opt.winding_steps)});
      if (m.name == "levelset" && opt.winding_coarse)
        args.insert (args.end (), {"-winding_coarse", "1"});
      if (m.name.rfind ("tvspline", 0) == 0 && opt.tv_fine_iterations > 0)
        args.insert (args.end (), {"-tv_fine_iterations", std::to_string (opt.tv_fine_iterations)});
      std::fprintf (stderr, "[run]   %-10s %-12s ... ", in->name.c_str (), m.label.c_str ());
      run.child = runChild (args, run.log_path, opt.timeout);
      run.report = readReport (run.log_path);
      if (!run.child.exitedOk ())
      {
        run.failure = run.child.describe ();
        if (run.report.count ("error"))
          run.failure += ": " + run.report["error"];
      }
      else if (!fileExists (run.mesh_path))
        run.failure = "no mesh written";
      std::fprintf (stderr, "%.1f s, %.0f MB%s%s\n", run.child.wall, run.child.maxrss_kb / 1024.0,
                    run.failure.empty () ? "" : ", FAILED: ", run.failure.c_str ());
      runs.push_back (run);
    }

  // ---- 3. metrics (after all children: this process grows here) ----
  std::map<std::string, std::unique_ptr<GroundTruth>> truths;
  std::map<std::string, MeshMetrics> self_check;
  for (const InputSpec* in : inputs)
  {
    if (truths.count (in->shape))
      continue;
    pcl_ext::numerics::IndexedMesh gt;
    const std::string off = opt.data_dir + "/" + in->shape + ".off";
    const pcl_ext::numerics::Status read = pcl_ext::io::loadMesh (off, gt);
    if (!read.ok)
    {
      std::fprintf (stderr, "bench_all: %s\n", read.message.c_str ());
      return 1;
    }
    truths[in->shape].reset (new GroundTruth (gt, metric_params));
    if (!truths[in->shape]->ok ())
    {
      std::fprintf (stderr, "bench_all: %s: %s\n", off.c_str (), truths[in->shape]->error ().c_str ());
      return 1;
    }
    self_check[in->shape] = truths[in->shape]->compare (gt);
  }
  for (Run& run : runs)
  {
    if (run.not_applicable || !run.failure.empty ())
      continue;
    pcl_ext::numerics::IndexedMesh mesh;
    const pcl_ext::numerics::Status read = pcl_ext::io::loadMesh (run.mesh_path, mesh);
    if (!read.ok)
    {
      run.failure = read.message;
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now ();
    run.metrics = truths[run.input->shape]->compare (mesh);
    if (!run.metrics.valid)
      run.failure = run.metrics.error;
    std::fprintf (stderr, "[score] %-10s %-12s %.1f s\n", run.input->name.c_str (), run.method->label.c_str (),
                  std::chrono::duration<double> (std::chrono::steady_clock::now () - t0).count ());
  }

  // ---- 4. the table ----
  std::string resolutionList;
  for (int r : opt.resolutions)
    resolutionList += (resolutionList.empty () ? "" : ", ") + (r > 0 ? std::to_string (r) : std::string ("automatic"));
  std::ostringstream md;
  char when[64];
  std::strftime (when, sizeof (when), "%Y-%m-%d %H:%M", std::localtime (&started_at));
  md << "# Benchmark results" << (opt.quick ? " (-quick smoke run)" : "") << "\n\n"
     << "Generated by `bench_all";
  for (int i = 1; i < argc; ++i)
    md << " " << argv[i];
  md << "` on " << when << " (source " << revision << "), " << std::thread::hardware_concurrency ()
     << " hardware threads. Levelset resolution " << resolutionList << ". Metric samples per side: "
     << metric_params.samples << ". Distances are fractions of the ground-truth bounding-box diagonal.\n\n";
  if (opt.corpus)
    md << corpusTables (runs, methods, self_check);
  md << "| input | method | status | wall s | CPU s | peak MB | time / Poisson | mem / Poisson | "
        "Chamfer-L1 ‰ | Hausdorff ‰ | F@0.2% | F@0.5% | F@1% | normal cons. | spurious % | "
        "missing % | components | boundary edges | non-manifold edges | χ |\n";
  md << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Run& run : runs)
  {
    const Run* poisson = nullptr;
    for (const Run& p : runs)
      if (p.input == run.input && p.method->name == "poisson" && !p.not_applicable && p.child.exitedOk ())
        poisson = &p;
    md << "| " << run.input->name << " | " << run.method->label << " | ";
    if (run.not_applicable || run.unavailable)
    {
      md << (run.unavailable ? "not available |" : "n/a (needs normals) |");
      for (int k = 0; k < 17; ++k)
        md << " – |";
      md << "\n";
      continue;
    }
    const bool ran = run.child.started;
    const bool scored = run.failure.empty () && run.metrics.valid;
    const double mb = run.child.maxrss_kb / 1024.0;
    md << (run.failure.empty () ? "ok" : "failed: " + run.failure) << " | "
       << cell (ran, format ("%.2f", run.child.wall)) << " | "
       << cell (ran, format ("%.2f", run.child.user + run.child.sys)) << " | "
       << cell (ran, format ("%.0f", mb)) << " | "
       << cell (ran && poisson, poisson ? format ("%.2f", run.child.wall / poisson->child.wall) : "") << " | "
       << cell (ran && poisson, poisson ? format ("%.2f", run.child.maxrss_kb / double (poisson->child.maxrss_kb)) : "") << " | ";
    if (!scored)
    {
      for (int k = 0; k < 12; ++k)
        md << "– | ";
      md << "\n";
      continue;
    }
    const MeshMetrics& m = run.metrics;
    auto f_at = [&m] (double tau) {
      for (std::size_t k = 0; k < m.f_thresholds.size (); ++k)
        if (std::abs (m.f_thresholds[k] - tau) < 1e-12)
          return format ("%.3f", m.fscore[k]);
      return std::string ("–");
    };
    md << format ("%.3f", 1e3 * m.chamfer_l1) << " | " << format ("%.2f", 1e3 * m.hausdorff) << " | "
       << f_at (0.002) << " | " << f_at (0.005) << " | " << f_at (0.01) << " | "
       << format ("%.4f", m.normal_consistency) << " | " << format ("%.2f", 100.0 * m.spurious_area) << " | "
       << format ("%.2f", 100.0 * m.missing_area) << " | " << m.topology.components << " | "
       << m.topology.boundary_edges << " | " << m.topology.non_manifold_edges << " | "
       << m.topology.euler << " |\n";
  }

  md << "\n## Notes\n\n";
  md << "- Inputs (sample_mesh, seed " << (opt.seeds.empty () ? std::to_string (kSampleSeed) : "as named")
     << (opt.quick ? ", -quick point counts" : "") << "):\n";
  for (const InputSpec* in : inputs)
  {
    md << "  - `" << in->name << "`: " << in->description << " (" << input_points[in->name]
       << " points in the file)\n";
  }
  md << "- Methods:\n";
  for (const MethodInfo& m : methods)
  {
    std::string settings;
    for (const Run& run : runs)
      if (run.method == &m && run.report.count ("settings"))
        settings = run.report.at ("settings");
    md << "  - `" << m.label << "`: " << (settings.empty () ? m.description : settings) << "\n";
  }
  md << "- Wall time, CPU time (user + system) and peak resident memory (ru_maxrss, MiB) are of the "
        "whole `bench_run` process: loading the PCD, reconstructing, writing the PLY. A `bench_run` "
        "that only loads its libraries peaks at "
     << format ("%.0f", floor.maxrss_kb / 1024.0) << " MiB. Runs are sequential; the machine is shared, so "
        "the 1-minute load average at the start of the runs is given below.\n";
  md << "- Topology is counted after merging boundary vertices closer than " << format ("%g", metric_params.weld_tolerance)
     << " of the diagonal (PCL's marching cubes returns one vertex per triangle corner, and the copies "
        "of a vertex differ in the last bits); the per-run notes give the topology as returned when "
        "the merge changes it. Hausdorff is the maximum over the metric samples.\n";
  md << "- Metric self-check (ground truth against itself):";
  for (const auto& kv : self_check)
  {
    const MeshMetrics& m = kv.second;
    md << " " << kv.first << ": Chamfer " << format ("%.2e", 1e3 * m.chamfer_l1) << " ‰, F@0.5% "
       << format ("%.4f", m.fscore.size () > 1 ? m.fscore[1] : 0.0) << ", normal cons. "
       << format ("%.4f", m.normal_consistency) << ", " << m.topology.components << " component(s), "
       << m.topology.boundary_edges << " boundary edges, χ = " << m.topology.euler << ";";
  }
  md << "\n\n### Per run\n\n| input | method | in-process reconstruct s | details | load avg at start |\n|---|---|---:|---|---:|\n";
  for (const Run& run : runs)
  {
    if (run.not_applicable || run.unavailable)
      continue;
    std::ostringstream details;
    for (const auto& kv : run.report)
      if (kv.first.compare (0, 6, "phase_") == 0)
        details << kv.first.substr (6, kv.first.size () - 6 - 8) << " " << format ("%.2f", std::atof (kv.second.c_str ())) << " s, ";
    if (run.report.count ("vertices"))
      details << run.report.at ("vertices") << " vertices, " << run.report.at ("polygons") << " polygons";
    if (run.metrics.valid && run.metrics.welded_vertices > 0)
    {
      const auto& a = run.metrics.topology_as_returned;
      const auto& w = run.metrics.topology;
      details << "; welding merged " << run.metrics.welded_vertices << " vertices";
      if (a.components != w.components || a.boundary_edges != w.boundary_edges ||
          a.non_manifold_edges != w.non_manifold_edges || a.euler != w.euler)
        details << "; as returned (unwelded): " << a.components << " components, " << a.boundary_edges
                << " boundary edges, " << a.non_manifold_edges << " non-manifold edges, χ = " << a.euler;
      else
        details << " (topology unchanged)";
    }
    if (run.metrics.valid && run.metrics.topology.non_manifold_vertices > 0)
      details << ", " << run.metrics.topology.non_manifold_vertices << " non-manifold vertices";
    if (!run.failure.empty ())
      details << " — " << run.failure << " (log: " << run.log_path << ")";
    md << "| " << run.input->name << " | " << run.method->label << " | "
       << (run.report.count ("reconstruct_seconds") ? format ("%.2f", std::atof (run.report.at ("reconstruct_seconds").c_str ())) : "–")
       << " | " << details.str () << " | " << format ("%.2f", run.child.load_before) << " |\n";
  }
  const double total = std::chrono::duration<double> (std::chrono::steady_clock::now () - t_start).count ();
  md << "\nTotal bench_all time: " << format ("%.0f", total) << " s.\n";

  std::fputs (md.str ().c_str (), stdout);
  std::fflush (stdout);
  std::ofstream out (opt.output);
  out << md.str ();
  if (!out)
  {
    std::fprintf (stderr, "bench_all: cannot write %s\n", opt.output.c_str ());
    return 1;
  }
  std::fprintf (stderr, "bench_all: table written to %s\n", opt.output.c_str ());
  if (!opt.readme.empty ())
  {
    std::string error;
    if (!writeReadmeSection (opt.readme, md.str (), opt.corpus, opt.output, error))
    {
      std::fprintf (stderr, "bench_all: -readme %s: %s\n", opt.readme.c_str (), error.c_str ());
      return 1;
    }
    std::fprintf (stderr, "bench_all: summary written into %s\n", opt.readme.c_str ());
  }
  return 0;
}
