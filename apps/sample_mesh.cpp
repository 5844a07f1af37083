// SPDX-License-Identifier: BSD-3-Clause
// sample_mesh: reproducible point clouds from a closed OFF mesh (test and benchmark inputs).

#include "cli_args.h"
#include <pcl_ext/geometry/mesh_sampling.h>
#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>

#include <pcl/console/print.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <sstream>
#include <string>

namespace {

void printHelp (const std::string& name, const pcl_ext::tools::ArgParser& parser)
{
  parser.printHelpPage ("Usage: " + name + " INPUT.off OUTPUT(.pcd|.ply|.xyz|.txt) -n N [options]\n\n"
                        "Samples N points area-weighted (uniform barycentric) from a triangle mesh, with the\n"
                        "outward face normals, then perturbs them. Same arguments -> same output bytes.\n\n",
                        "\nPCD and PLY are binary (pcl::PointNormal, or pcl::PointXYZ with -no_normals); .xyz/.txt is\n"
                        "text, 'x y z [nx ny nz]' per line.\n");
}

int run (int argc, char** argv)
{
  pcl_ext::numerics::SamplingOptions options;
  long long n = 0;
  long long seed = options.seed;
  bool no_normals = false;

  const auto fmt = [] (double v) {
    std::ostringstream o;
    o << v;
    return o.str ();
  };
  pcl_ext::tools::ArgParser parser;
  parser.addCustom ("-n", [&n] (const std::string& v) { return pcl_ext::tools::parseInteger (v, 1, 1000000000LL, n); },
                    "an integer in [1, 1e9]", {"N", "points drawn before holes are cut (required, > 0)"});
  parser.addCustom ("-seed", [&seed] (const std::string& v) { return pcl_ext::tools::parseInteger (v, 0, 4294967295LL, seed); },
                    "an integer in [0, 2^32 - 1]",
                    {"S", "seed of the std::mt19937 (default " + std::to_string (seed) + ")"});
  parser.addCustom ("-noise", [&options] (const std::string& v) { return pcl_ext::tools::parseDouble (v, options.noise) && options.noise >= 0.0; },
                    "a number >= 0",
                    {"SIGMA", "Gaussian position noise, fraction of the bounding-box diagonal, along uniformly random "
                              "directions (default " + fmt (options.noise) + ")"});
  parser.addCustom ("-normal_noise", [&options] (const std::string& v) {
                      return pcl_ext::tools::parseDouble (v, options.normal_noise_degrees) &&
                             options.normal_noise_degrees >= 0.0 && options.normal_noise_degrees <= 180.0; },
                    "degrees in [0, 180]",
                    {"DEG", "tilt normals uniformly within a cap of DEG degrees (default " +
                                fmt (options.normal_noise_degrees) + ")"});
  parser.addCustom ("-holes", [&options] (const std::string& v) { return pcl_ext::tools::parseInt (v, options.holes) && options.holes >= 0; },
                    "an integer >= 0",
                    {"K", "cut K holes around farthest-point-spread seed samples (default " +
                              std::to_string (options.holes) + ")"});
  parser.addCustom ("-hole_radius", [&options] (const std::string& v) { return pcl_ext::tools::parseDouble (v, options.hole_radius) && options.hole_radius >= 0.0; },
                    "a number >= 0", {"R", "hole radius, fraction of the diagonal (default " + fmt (options.hole_radius) + ")"});
  parser.addCustom ("-outliers", [&options] (const std::string& v) { return pcl_ext::tools::parseDouble (v, options.outliers) && options.outliers >= 0.0 && options.outliers <= 10.0; },
                    "a fraction in [0, 10]",
                    {"F", "add F x (points kept) outliers uniform in the bounding box enlarged by 10 % per side, "
                          "with random normals (default " + fmt (options.outliers) + ")"});
  parser.addSwitch ("-no_normals", no_normals, "write x y z only (pcl::PointXYZ)");

  std::vector<std::string> positionals;
  std::string error;
  if (!parser.parse (argc, argv, positionals, error))
  {
    std::cerr << "sample_mesh: error: " << error << "\n";
    return 1;
  }
  if (parser.help ())
  {
    printHelp (pcl_ext::tools::programName (argv[0]), parser);
    return 0;
  }
  if (positionals.size () != 2)
  {
    std::cerr << "sample_mesh: error: expected INPUT.off and OUTPUT, got " << positionals.size ()
              << " file argument(s) (see -h)\n";
    return 1;
  }
  if (!parser.given ("-n"))
  {
    std::cerr << "sample_mesh: error: -n N is required\n";
    return 1;
  }
  options.num_points = static_cast<std::size_t> (n);
  options.seed = static_cast<std::uint32_t> (seed);

  pcl_ext::numerics::IndexedMesh mesh;
  pcl_ext::numerics::Status status = pcl_ext::io::readOFF (positionals[0], mesh);
  if (!status.ok)
  {
    std::cerr << "sample_mesh: error: " << status.message << "\n";
    return 1;
  }
  pcl_ext::numerics::SampledCloud samples;
  status = pcl_ext::numerics::sampleMesh (mesh, options, samples);
  if (!status.ok)
  {
    std::cerr << "sample_mesh: error: " << status.message << "\n";
    return 1;
  }
  if (samples.points.empty ())
  {
    std::cerr << "sample_mesh: error: the holes removed every point\n";
    return 1;
  }
  pcl::console::setVerbosityLevel (pcl::console::L_ALWAYS); // we report write errors ourselves
  status = pcl_ext::io::saveSamples (positionals[1], samples, !no_normals);
  if (!status.ok)
  {
    std::cerr << "sample_mesh: error: " << status.message << "\n";
    return 1;
  }
  std::cout << "sample_mesh: " << samples.points.size () << " points (" << samples.drawn << " drawn, "
            << samples.hole_centers.size () << " holes, " << samples.outliers << " outliers) -> " << positionals[1] << "\n";
  return 0;
}

} // namespace

int main (int argc, char** argv)
{
  return pcl_ext::tools::guardedMain ("sample_mesh", [&] { return run (argc, argv); });
}
