# morpho tests (CTest).
#   test_*.c   C tests linked against the library; each is one CTest test.
#   test_*.sh  shell tests of the command-line tool: bash SCRIPT MORPHO SOURCE_DIR
# Environment for every test: MORPHO_SOURCE (source tree), MORPHO_BIN (tool).
# The shipped curves are found as an installed program finds them: in the
# share/morpho/ staged beside the build's binaries.
set(MORPHO_TEST_ENV
  "MORPHO_SOURCE=${CMAKE_SOURCE_DIR}"
  "MORPHO_BIN=$<TARGET_FILE:morpho>"
  "MORPHO_MPI=$<IF:$<BOOL:${MORPHO_MPI}>,ON,OFF>")

file(GLOB MORPHO_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src IN LISTS MORPHO_C_TESTS)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  if(name STREQUAL "test_api" OR name STREQUAL "test_embed_threads")
    # an embedding program: the shared library and its public headers only
    find_package(Threads REQUIRED)
    target_link_libraries(${name} PRIVATE morpho_shared m Threads::Threads)
  else()
    target_link_libraries(${name} PRIVATE morpho_internal)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${MORPHO_TEST_ENV}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
endforeach()
# a lost wake-up in the analysis thread's ring hangs: fail it in a minute, not ten
set_tests_properties(test_pipe test_pipe_fail PROPERTIES TIMEOUT 60)

# The executor on two MPI ranks (design/mpi.c), when MPI is built.  Under
# the sanitizers the ranks run without LeakSanitizer: Open MPI never frees
# what MPI_Init and its plugins allocate (see tests/test_distributed.sh).
set(MORPHO_MPI_ASAN_ENV "")
if(MORPHO_SANITIZE)
  set(MORPHO_MPI_ASAN_ENV "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1")
endif()
if(MORPHO_MPI)
  add_test(NAME test_tasks_mpi COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -n 2 $<TARGET_FILE:test_tasks>)
  set_tests_properties(test_tasks_mpi PROPERTIES ENVIRONMENT
    "${MORPHO_TEST_ENV};OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${MORPHO_MPI_ASAN_ENV}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 300)
endif()

file(GLOB MORPHO_SH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(src IN LISTS MORPHO_SH_TESTS)
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${src} $<TARGET_FILE:morpho> ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${MORPHO_TEST_ENV}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
endforeach()

# The fuzz harnesses: replayed on their corpora here, fuzzed with MORPHO_FUZZ.
add_subdirectory(fuzz)

# The Python package and its example (src/python), on the staged package.
if(MORPHO_PYTHON)
  set(MORPHO_PY_ENV ${MORPHO_TEST_ENV} "PYTHONPATH=${CMAKE_BINARY_DIR}/python")
  add_test(NAME test_python COMMAND ${Python3_EXECUTABLE} -m unittest discover -s ${CMAKE_CURRENT_SOURCE_DIR}/python -v)
  add_test(NAME test_python_example COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/src/python/examples/sweep_bore.py
    ${CMAKE_SOURCE_DIR}/problems/fig3-config4.json -n 4 --out ${CMAKE_CURRENT_BINARY_DIR}/sweep-bore.png)
  set_tests_properties(test_python test_python_example PROPERTIES ENVIRONMENT "${MORPHO_PY_ENV}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
  set_tests_properties(test_python_example PROPERTIES PASS_REGULAR_EXPRESSION "largest: [0-9.]+ mm\\^2")
endif()

# An install used from outside the tree (tests/install/install.sh): one build
# and install (the fixture), then a test per way of using it.
set(MORPHO_INSTALL_WORK ${CMAKE_CURRENT_BINARY_DIR}/install-work)
set(MORPHO_INSTALL_SH ${CMAKE_CURRENT_SOURCE_DIR}/install/install.sh)
add_test(NAME install_setup COMMAND bash ${MORPHO_INSTALL_SH} setup ${MORPHO_INSTALL_WORK} ${CMAKE_SOURCE_DIR})
add_test(NAME install_cleanup COMMAND bash ${MORPHO_INSTALL_SH} cleanup ${MORPHO_INSTALL_WORK} ${CMAKE_SOURCE_DIR})
set_tests_properties(install_setup PROPERTIES FIXTURES_SETUP morpho_install TIMEOUT 900)
set_tests_properties(install_cleanup PROPERTIES FIXTURES_CLEANUP morpho_install)
foreach(way pkgconfig cmake python tool)
  add_test(NAME test_install_${way} COMMAND bash ${MORPHO_INSTALL_SH} ${way} ${MORPHO_INSTALL_WORK} ${CMAKE_SOURCE_DIR})
  set_tests_properties(test_install_${way} PROPERTIES FIXTURES_REQUIRED morpho_install TIMEOUT 300)
endforeach()

# The allocation-failure test replaces the allocator, which the sanitizers own: it skips under them.
set_tests_properties(test_oom PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
