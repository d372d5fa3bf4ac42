# Google Benchmark executables. A performance figure is a ratio against a baseline in the same run.
if(PANOPTES_WITH_SIM)
  add_executable(render_bench render_bench.cc)
  target_link_libraries(render_bench PRIVATE panoptes::validation panoptes::sim benchmark::benchmark TBB::tbb)
endif()
add_executable(allan_bench allan_bench.cc)
target_link_libraries(allan_bench PRIVATE panoptes::core benchmark::benchmark)
add_executable(roi_bench roi_bench.cc)
target_link_libraries(roi_bench PRIVATE panoptes::core benchmark::benchmark)
