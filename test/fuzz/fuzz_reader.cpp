// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target of one reader of pcl_ext_io, chosen at compile time by PCL_EXT_FUZZ_FORMAT
// (pcd, ply, xyz, off): the input bytes are written to a file of that extension and read the way
// pcd_to_mesh (io::loadCloud) and the viewer (io::loadMesh) read it. Any crash, sanitizer report,
// timeout or out-of-memory is a finding; a refused file is not. Built by scripts/fuzz.sh.
#include <pcl_ext/io/cloud_io.h>
#include <pcl_ext/io/mesh_io.h>

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#ifndef PCL_EXT_FUZZ_FORMAT
#error "define PCL_EXT_FUZZ_FORMAT (pcd, ply, xyz or off)"
#endif
#define PCL_EXT_FUZZ_STR2(x) #x
#define PCL_EXT_FUZZ_STR(x) PCL_EXT_FUZZ_STR2 (x)

namespace {

const std::string&
inputPath ()
{
  // /dev/shm: the file lives in memory, and one per process (libFuzzer -jobs / -workers).
  static const std::string path = "/dev/shm/pcl_ext_fuzz_" + std::to_string (static_cast<long> (::getpid ())) + "." +
                                  PCL_EXT_FUZZ_STR (PCL_EXT_FUZZ_FORMAT);
  return path;
}

} // namespace

extern "C" int
LLVMFuzzerTestOneInput (const std::uint8_t* data, std::size_t size)
{
  const std::string& path = inputPath ();
  std::FILE* f = std::fopen (path.c_str (), "wb");
  if (!f)
    return 0;
  const bool written = std::fwrite (data, 1, size, f) == size;
  if (std::fclose (f) != 0 || !written)
    return 0;
  const std::string ext = PCL_EXT_FUZZ_STR (PCL_EXT_FUZZ_FORMAT);
  if (ext != "off")
  {
    pcl_ext::io::LoadedCloud cloud;
    (void) pcl_ext::io::loadCloud (path, true, cloud);
  }
  if (ext == "ply" || ext == "off")
  {
    pcl_ext::numerics::IndexedMesh mesh;
    (void) pcl_ext::io::loadMesh (path, mesh);
  }
  std::remove (path.c_str ());
  return 0;
}
