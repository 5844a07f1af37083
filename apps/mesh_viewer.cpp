// SPDX-License-Identifier: BSD-3-Clause
// mesh_viewer: meshes and point clouds in one window (pcl_ext_view), or an offscreen PNG.
//
// Exit codes: 0 success, 1 error (bad arguments, unreadable file, no display, rendering or
// writing failed); on error one line "mesh_viewer: error: ..." on stderr and no PNG is left.

#include "cli_args.h"
#include "mesh_view.h"

#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>

#include <pcl/console/print.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Failure : std::runtime_error
{
  explicit Failure (const std::string& what) : std::runtime_error (what) {}
};

void printHelp (const std::string& name, const pcl_ext::tools::ArgParser& parser)
{
  parser.printHelpPage (
      "Usage: " + name + " FILE [FILE ...] [options]\n\n"
      "Shows meshes (.ply, .obj, .vtk, .stl, .off) in the right half of the window and point clouds\n"
      "(.pcd, point-only .ply, .xyz/.txt 'x y z [nx ny nz]' per line) in the left half, seen by one camera.\n",
      "Rendering needs an X display; without one: xvfb-run -a -s \"-screen 0 1600x1200x24\" " + name + " ...\n"
      "Exit status: 0 success, 1 error.\n");
}

/** A .ply is a mesh when it has faces, else a cloud. */
void loadFile (const std::string& path, pcl_ext::view::Scene& scene)
{
  std::error_code ec;
  if (!fs::is_regular_file (path, ec))
    throw Failure ("'" + path + "' does not exist or is not a regular file");
  if (fs::file_size (path, ec) == 0)
    throw Failure ("'" + path + "' is empty");
  const std::string ext = pcl_ext::io::lowerExtension (path);
  if (ext == ".ply" || ext == ".obj" || ext == ".vtk" || ext == ".stl" || ext == ".off")
  {
    auto mesh = std::make_shared<pcl::PolygonMesh> ();
    const pcl_ext::numerics::Status read = pcl_ext::io::loadPolygonMesh (path, *mesh);
    if (!read.ok)
      throw Failure (read.message);
    if (!mesh->polygons.empty ())
    {
      if (mesh->cloud.width * mesh->cloud.height == 0)
        throw Failure ("mesh '" + path + "' has faces but no vertices");
      scene.meshes.push_back (mesh);
      return;
    }
    if (ext != ".ply")
      throw Failure ("'" + path + "' has no faces");
  }
  else if (ext != ".pcd" && ext != ".xyz" && ext != ".txt")
    throw Failure ("unknown extension '" + ext + "' of '" + path + "' (use .ply, .obj, .vtk, .stl, .off, .pcd, .xyz or .txt)");
  pcl_ext::io::LoadedCloud in;
  const pcl_ext::numerics::Status read = pcl_ext::io::loadCloud (path, false, in);
  if (!read.ok)
    throw Failure (read.message);
  scene.clouds.push_back (in.xyz);
}

int run (int argc, char** argv)
{
  std::string screenshot, size = "1200x600";
  pcl_ext::view::ViewOptions options;
  pcl_ext::tools::ArgParser parser;
  parser.addString ("-screenshot", screenshot, {"FILE.png", "render offscreen to FILE.png instead of opening a window"});
  parser.addString ("-screenshot_size", size, {"WxH", "image or window size in pixels (default " + size + ")"});
  parser.addSwitch ("-distance_colors", options.distance_colors,
                    "colour the meshes by the distance of each vertex to the nearest point of the clouds, in % "
                    "of the clouds' bounding-box diagonal");
  parser.addSwitch ("-wireframe", options.wireframe, "start with the meshes in wireframe");
  parser.addVerbatim (pcl_ext::view::keyHelp ());
  std::vector<std::string> files;
  std::string error;
  if (!parser.parse (argc, argv, files, error))
    throw Failure (error);
  if (parser.help ())
  {
    printHelp (pcl_ext::tools::programName (argv[0]), parser);
    return 0;
  }
  if (files.empty ())
    throw Failure ("no file given (see -h)");
  if (!pcl_ext::view::parseSize (size, options.width, options.height))
    throw Failure ("invalid -screenshot_size '" + size + "' (expected WxH, each 16 to 8192)");
  if (parser.given ("-screenshot") && pcl_ext::io::lowerExtension (screenshot) != ".png")
    throw Failure ("-screenshot '" + screenshot + "' must end in .png");

  pcl_ext::view::Scene scene;
  for (const std::string& f : files)
    loadFile (f, scene);
  std::string names;
  for (const std::string& f : files)
    names += (names.empty () ? "" : ", ") + fs::path (f).filename ().string ();
  scene.title = "mesh_viewer: " + names;

  try
  {
    if (parser.given ("-screenshot"))
    {
      const pcl_ext::view::DistanceSummary d = pcl_ext::view::saveScreenshot (scene, options, screenshot);
      std::ostringstream o;
      o << "screenshot: " << screenshot << " (" << options.width << "x" << options.height << ")";
      if (options.distance_colors && d.computed)
        o << ", distance to the points: max " << d.max_percent << " %, mean " << d.mean_percent
          << " % of the diagonal " << d.diagonal;
      std::cout << o.str () << std::endl;
    }
    else
    {
      std::cout << pcl_ext::view::keyHelp () << std::flush;
      pcl_ext::view::showInteractive (scene, options);
    }
  }
  catch (const pcl_ext::view::ViewError& e)
  {
    throw Failure (e.what ());
  }
  return 0;
}

} // namespace

int main (int argc, char** argv)
{
  return pcl_ext::tools::guardedMain ("mesh_viewer", [&] { return run (argc, argv); });
}
