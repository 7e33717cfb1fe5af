# morpho tests (CTest).
#   test_*.c   C tests linked against the library; each is one CTest test.
#   test_*.sh  shell tests of the command-line tool: bash SCRIPT MORPHO SOURCE_DIR
# Environment for every test: MORPHO_SOURCE (source tree), MORPHO_BIN (tool),
# MORPHO_ACTUATORS (shipped curves).
set(MORPHO_TEST_ENV
  "MORPHO_SOURCE=${CMAKE_SOURCE_DIR}"
  "MORPHO_BIN=$<TARGET_FILE:morpho>"
  "MORPHO_ACTUATORS=${CMAKE_SOURCE_DIR}/problems/actuators")

file(GLOB MORPHO_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src IN LISTS MORPHO_C_TESTS)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE morpho_lib)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${MORPHO_TEST_ENV}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
endforeach()

file(GLOB MORPHO_SH_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(src IN LISTS MORPHO_SH_TESTS)
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${src} $<TARGET_FILE:morpho> ${CMAKE_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${MORPHO_TEST_ENV}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
endforeach()
