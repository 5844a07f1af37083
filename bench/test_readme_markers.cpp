// SPDX-License-Identifier: BSD-3-Clause
// bench_all -readme: the tables go strictly between the README's marker lines.

#include "readme_markers.h"

#include <gtest/gtest.h>

#include <string>

TEST (ReadmeMarkers, ReplacesOnlyBetweenTheMarkerLines)
{
  const std::string text = "intro\n<!-- X:BEGIN -->\nold 1\nold 2\n<!-- X:END -->\nafter\n";
  std::string out, error;
  ASSERT_TRUE (pcl_ext::bench::replaceBetweenMarkers (text, "<!-- X:BEGIN -->", "<!-- X:END -->", "new", out, error))
    << error;
  EXPECT_EQ (out, "intro\n<!-- X:BEGIN -->\nnew\n<!-- X:END -->\nafter\n");
  // Idempotent: writing the same content again gives the same text.
  std::string again;
  ASSERT_TRUE (pcl_ext::bench::replaceBetweenMarkers (out, "<!-- X:BEGIN -->", "<!-- X:END -->", "new\n", again, error));
  EXPECT_EQ (again, out);
}

TEST (ReadmeMarkers, RefusesMissingDuplicateOrReversedMarkers)
{
  std::string out = "untouched", error;
  EXPECT_FALSE (pcl_ext::bench::replaceBetweenMarkers ("a\n<!-- B -->\nb\n", "<!-- B -->", "<!-- E -->", "x", out, error));
  EXPECT_FALSE (error.empty ());
  EXPECT_FALSE (pcl_ext::bench::replaceBetweenMarkers ("<!-- B -->\n<!-- E -->\n<!-- B -->\n", "<!-- B -->", "<!-- E -->", "x", out, error));
  EXPECT_FALSE (pcl_ext::bench::replaceBetweenMarkers ("<!-- E -->\nb\n<!-- B -->\n", "<!-- B -->", "<!-- E -->", "x", out, error));
  EXPECT_EQ (out, "untouched");
}
