# Fuzz harnesses (tests/fuzz/): one per loader, and the engine behind them (simulate).
#   MORPHO_FUZZ=ON (clang): each harness is a libFuzzer binary fuzz_NAME,
#     run as  fuzz_NAME -dict=tests/fuzz/NAME.dict CORPUS problems/ ...
#     (.ci/run: tests/fuzz/run.sh runs each for a minute).
#   normal build: each harness is linked with replay.c into replay_NAME, and
#     the CTest test fuzz_replay_NAME runs it on the seed corpus and on the
#     regression corpus tests/fuzz/regressions/NAME/ (inputs that once crashed).
set(MORPHO_FUZZ_HARNESSES scene curve problem simulate)
set(MORPHO_FUZZ_SEEDS_scene ${CMAKE_SOURCE_DIR}/problems ${CMAKE_SOURCE_DIR}/tests/data)
set(MORPHO_FUZZ_SEEDS_curve ${CMAKE_SOURCE_DIR}/problems/actuators ${CMAKE_SOURCE_DIR}/tests/data)
set(MORPHO_FUZZ_SEEDS_problem ${CMAKE_SOURCE_DIR}/problems ${CMAKE_SOURCE_DIR}/tests/data)
set(MORPHO_FUZZ_SEEDS_simulate ${CMAKE_SOURCE_DIR}/problems ${CMAKE_SOURCE_DIR}/tests/data)

foreach(h IN LISTS MORPHO_FUZZ_HARNESSES)
  set(regress ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${h})
  if(MORPHO_FUZZ)
    add_executable(fuzz_${h} fuzz_${h}.c)
    target_link_libraries(fuzz_${h} PRIVATE morpho_internal)
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(replay_${h} fuzz_${h}.c replay.c)
    target_link_libraries(replay_${h} PRIVATE morpho_internal)
    add_test(NAME fuzz_replay_${h} COMMAND replay_${h} ${MORPHO_FUZZ_SEEDS_${h}} ${regress})
    set_tests_properties(fuzz_replay_${h} PROPERTIES ENVIRONMENT "${MORPHO_TEST_ENV}"
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
  endif()
endforeach()
