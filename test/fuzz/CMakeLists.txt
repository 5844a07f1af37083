# SPDX-License-Identifier: BSD-3-Clause
# libFuzzer targets of the readers (PCL_EXT_FUZZ=ON, clang; scripts/fuzz.sh builds and runs them).
foreach(format pcd ply xyz off)
  add_executable(fuzz_${format} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE PCL_EXT_FUZZ_FORMAT=${format})
  target_link_libraries(fuzz_${format} PRIVATE pcl_ext_io)
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
endforeach()
