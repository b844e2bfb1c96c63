# Tests mirror the library folders. Each subfolder registers its gtest executables with
# mssfem_add_test(); tests labelled "mpi" or "dealii" are not part of the sanitizer build.
include(GoogleTest)

# The spec's test vectors live in ../shared/docs beside the checkout; tests/data holds a copy for
# checkouts without it (identical file, see tests/data/README.md).
set(MSSFEM_TEST_DOCS_DIR ${PROJECT_SOURCE_DIR}/../shared/docs)
if(NOT EXISTS ${MSSFEM_TEST_DOCS_DIR}/brick_testvectors.json)
  set(MSSFEM_TEST_DOCS_DIR ${PROJECT_SOURCE_DIR}/tests/data)
endif()

function(mssfem_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main mssfem::options)
  target_compile_definitions(${name} PRIVATE
    MSSFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MSSFEM_SHARED_DOCS_DIR="${MSSFEM_TEST_DOCS_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}"
                       WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

foreach(dir mesh materials mss models solvers fem_reference distributed experiments bench simulate reliability python architecture)
  if(dir STREQUAL "python" AND NOT (MSSFEM_WITH_PYTHON AND MSSFEM_WITH_DEALII))
    continue()
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    if(MSSFEM_WITH_DEALII OR NOT dir MATCHES "solvers|fem_reference|distributed|experiments|bench|simulate|reliability|python|architecture")
      add_subdirectory(${dir})
    endif()
  endif()
endforeach()
