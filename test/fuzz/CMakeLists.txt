# SPDX-License-Identifier: BSD-3-Clause
# libFuzzer targets of the readers (PCL_EXT_FUZZ=ON, clang; scripts/fuzz.sh builds and runs them).
# The readers are compiled here from pcl_ext_io's own sources, with the numerics' headers but not
# their sources (pcl_ext_io calls nothing compiled in pcl_ext_numerics but core/types.cpp): the
# sanitized build of the solvers is not needed to fuzz a file reader, and it is most of the time
# of this build (test stage 3 in CI).
get_target_property(pcl_ext_io_sources pcl_ext_io SOURCES)
list(TRANSFORM pcl_ext_io_sources PREPEND ${PROJECT_SOURCE_DIR}/)
add_library(pcl_ext_io_fuzz STATIC ${pcl_ext_io_sources} ${PROJECT_SOURCE_DIR}/src/core/types.cpp)
target_include_directories(pcl_ext_io_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(pcl_ext_io_fuzz SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_link_libraries(pcl_ext_io_fuzz PUBLIC Eigen3::Eigen OpenVDB::openvdb TBB::tbb pcl_common pcl_io)
foreach(format pcd ply xyz off)
  add_executable(fuzz_${format} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE PCL_EXT_FUZZ_FORMAT=${format})
  target_link_libraries(fuzz_${format} PRIVATE pcl_ext_io_fuzz)
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
endforeach()
