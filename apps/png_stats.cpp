// SPDX-License-Identifier: BSD-3-Clause
// png_stats FILE.png: size of a PNG and how much of each half is not background, for the
// screenshot tests (test/cli/view_tests.sh). The background is the most frequent colour; a pixel is
// covered when a channel differs from it by more than 24 (of 255). Prints one line:
//   width W height H background R,G,B left_coverage F right_coverage F halves_differ F
// (fractions in [0, 1]; halves_differ: pixels where the left half and the right half differ).
// Exit status 1 (one line on stderr) when the file is not a readable 8-bit PNG.

#include <vtkImageData.h>
#include <vtkPNGReader.h>
#include <vtkSmartPointer.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

int main (int argc, char** argv)
{
  if (argc != 2)
  {
    std::fprintf (stderr, "usage: %s FILE.png\n", argv[0]);
    return 2;
  }
  auto reader = vtkSmartPointer<vtkPNGReader>::New ();
  if (!reader->CanReadFile (argv[1]))
  {
    std::fprintf (stderr, "png_stats: error: '%s' is not a readable PNG\n", argv[1]);
    return 1;
  }
  reader->SetFileName (argv[1]);
  reader->Update ();
  vtkImageData* image = reader->GetOutput ();
  int dims[3] = {0, 0, 0};
  image->GetDimensions (dims);
  const int w = dims[0], h = dims[1], nc = image->GetNumberOfScalarComponents ();
  if (w <= 1 || h <= 0 || image->GetScalarType () != VTK_UNSIGNED_CHAR || nc < 1)
  {
    std::fprintf (stderr, "png_stats: error: '%s' is not an 8-bit image\n", argv[1]);
    return 1;
  }
  const auto* px = static_cast<const unsigned char*> (image->GetScalarPointer ());
  const auto rgb = [&] (int x, int y, int c) { return static_cast<int> (px[(static_cast<long> (y) * w + x) * nc + (nc >= 3 ? c : 0)]); };
  std::map<long, long> histogram;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      ++histogram[(rgb (x, y, 0) << 16) | (rgb (x, y, 1) << 8) | rgb (x, y, 2)];
  long background = 0, best = -1;
  for (const auto& [colour, count] : histogram)
    if (count > best)
    {
      best = count;
      background = colour;
    }
  const int bg[3] = {static_cast<int> (background >> 16) & 255, static_cast<int> (background >> 8) & 255,
                     static_cast<int> (background) & 255};
  const auto differs = [] (const int a[3], const int b[3]) {
    for (int c = 0; c < 3; ++c)
      if (std::abs (a[c] - b[c]) > 24)
        return true;
    return false;
  };
  const int half = w / 2;
  long left = 0, right = 0, apart = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < half; ++x)
    {
      const int l[3] = {rgb (x, y, 0), rgb (x, y, 1), rgb (x, y, 2)};
      const int r[3] = {rgb (x + half, y, 0), rgb (x + half, y, 1), rgb (x + half, y, 2)};
      left += differs (l, bg);
      right += differs (r, bg);
      apart += differs (l, r);
    }
  const double n = static_cast<double> (half) * h;
  std::printf ("width %d height %d background %d,%d,%d left_coverage %.4f right_coverage %.4f halves_differ %.4f\n",
               w, h, bg[0], bg[1], bg[2], left / n, right / n, apart / n);
  return 0;
}
