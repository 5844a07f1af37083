// SPDX-License-Identifier: BSD-3-Clause
// bench_run: one reconstruction per process, so that bench_all can measure its wall time, CPU time
// and peak memory from outside (wait4). Prints "bench_run: key value" lines on stdout.

#include "cli_args.h"
#include "methods.h"

#include <pcl_ext/io/mesh_io.h>

#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

using pcl_ext::bench::Method;
using pcl_ext::bench::MethodOptions;
using pcl_ext::bench::MethodReport;

enum ExitCode { kOk = 0, kUsage = 1, kFailed = 2, kNeedsNormals = 3 };

void
printHelp (const std::string& argv0, const pcl_ext::tools::ArgParser& parser)
{
  std::string methods;
  for (const auto& m : pcl_ext::bench::methods ())
  {
    char line[512];
    std::snprintf (line, sizeof (line), "  %-10s %s%s\n", m.name, m.description, m.needs_normals ? " (needs normals)" : "");
    methods += line;
  }
  parser.printHelpPage ("Usage: " + argv0 + " METHOD INPUT.pcd OUTPUT.ply [options]\n"
                        "       " + argv0 + " -list\n\n"
                        "Runs one surface reconstruction and writes the mesh (binary .ply; .obj, .vtk, .stl by extension).\n",
                        "Exit codes: 0 ok, 1 usage, 2 failed, 3 method needs normals the input lacks.\nMethods:\n" + methods);
}

bool
hasNormals (const pcl::PCLPointCloud2& cloud)
{
  return pcl::getFieldIndex (cloud, "normal_x") >= 0 && pcl::getFieldIndex (cloud, "normal_y") >= 0 &&
         pcl::getFieldIndex (cloud, "normal_z") >= 0;
}

int
run (int argc, char** argv)
{
  MethodOptions options;
  pcl_ext::tools::ArgParser parser;
  bool list = false;
  parser.addIntInRange ("-resolution", options.resolution, 1, 1 << 20, "a positive integer",
                        {"N", "levelset: cells along the longest side (default 256); hoppe: grid cells per axis "
                              "(default 128)"});
  parser.addIntInRange ("-depth", options.depth, 1, 1 << 20, "a positive integer",
                        {"D", "poisson: octree depth (default 8)"});
  parser.addIntInRange ("-winding_steps", options.winding_steps, 1, 1 << 20, "a positive integer",
                        {"W", "levelset: coarsest-level steps after the winding number (sweeps)"});
  parser.addIntInRange ("-winding_coarse", options.winding_coarse, 1, 1 << 20, "a positive integer",
                        {"1", "levelset: winding number on the coarsest level, then every level (winding_finest = "
                              "false; sweeps)"});
  parser.addIntInRange ("-tv_fine_iterations", options.tv_fine_iterations, 1, 1 << 20, "a positive integer",
                        {"I", "tvspline: split Bregman iterations of every finer level (sweeps)"});
  parser.addSwitch ("-list", list,
                    "print the methods: name, needs_normals (0/1), follows_resolution (0/1), description");
  std::vector<std::string> positionals;
  std::string error;
  if (!parser.parse (argc, argv, positionals, error))
  {
    std::fprintf (stderr, "bench_run: %s\n", error.c_str ());
    return kUsage;
  }
  if (parser.help ())
  {
    printHelp (argv[0], parser);
    return kOk;
  }
  if (list)
  {
    for (const auto& m : pcl_ext::bench::methods ())
      std::printf ("%s %d %d %s\n", m.name, m.needs_normals ? 1 : 0, m.follows_resolution ? 1 : 0,
                   m.description);
    return kOk;
  }
  if (positionals.size () != 3)
  {
    printHelp (argv[0], parser);
    return kUsage;
  }
  const Method* method = pcl_ext::bench::findMethod (positionals[0]);
  if (!method)
  {
    std::fprintf (stderr, "bench_run: unknown method '%s' (see -list)\n", positionals[0].c_str ());
    return kUsage;
  }
  const std::string input_path = positionals[1], output_path = positionals[2];

  pcl::PCLPointCloud2 input;
  if (pcl::io::loadPCDFile (input_path, input) < 0 || input.width * input.height == 0)
  {
    std::fprintf (stderr, "bench_run: cannot read a non-empty cloud from '%s'\n", input_path.c_str ());
    return kFailed;
  }
  const bool normals = hasNormals (input);
  std::printf ("bench_run: input_points %u\nbench_run: input_normals %d\n", input.width * input.height,
               normals ? 1 : 0);
  if (method->needs_normals && !normals)
  {
    std::printf ("bench_run: n/a (needs normals)\n");
    return kNeedsNormals;
  }

  pcl::PolygonMesh mesh;
  MethodReport report;
  const auto start = std::chrono::steady_clock::now ();
  method->run (input, normals, options, mesh, report);
  const double seconds = std::chrono::duration<double> (std::chrono::steady_clock::now () - start).count ();
  std::printf ("bench_run: settings %s\n", report.settings.c_str ());
  std::printf ("bench_run: reconstruct_seconds %.6f\n", seconds);
  for (const auto& kv : report.values)
    std::printf ("bench_run: %s %.6f\n", kv.first.c_str (), kv.second);
  std::printf ("bench_run: vertices %u\nbench_run: polygons %zu\n", mesh.cloud.width * mesh.cloud.height,
               mesh.polygons.size ());
  if (!report.error.empty () || mesh.polygons.empty ())
  {
    std::printf ("bench_run: error %s\n", report.error.empty () ? "empty mesh" : report.error.c_str ());
    return kFailed;
  }
  const pcl_ext::numerics::Status saved = pcl_ext::io::saveMesh (output_path, mesh);
  if (!saved.ok)
  {
    std::fprintf (stderr, "bench_run: %s\n", saved.message.c_str ());
    return kFailed;
  }
  return kOk;
}

} // namespace

int
main (int argc, char** argv)
{
  pcl::console::setVerbosityLevel (pcl::console::L_WARN);
  try
  {
    const int code = run (argc, argv);
    std::fflush (stdout);
    return code;
  }
  catch (const std::exception& e)
  {
    // Includes std::bad_alloc; bench_all reports it as a failure with this message.
    std::printf ("bench_run: error exception: %s\n", e.what ());
    std::fflush (stdout);
    return kFailed;
  }
}
