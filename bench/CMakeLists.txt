# Benchmarks (Google Benchmark or timed drivers that print figures); never part of ctest timing.
file(GLOB _bench_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS _bench_dirs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    if(MSSFEM_WITH_DEALII OR NOT dir MATCHES "fem_reference|experiments|driver|distributed")
      add_subdirectory(${dir})
    endif()
  endif()
endforeach()
