# libFuzzer targets, one per parser or stage that takes outside input: fuzz_NAME.cpp defines
# LLVMFuzzerTestOneInput. With -DOBSCURA_FUZZ=ON (clang, the asan-clang preset) each is linked with
# libFuzzer's main as fuzz_NAME (run by `make fuzz` through run.sh). With the test suite, each is
# also linked with replay_main.cpp as fuzz_replay_NAME, and a ctest feeds it every file of
# corpus/NAME and regressions/NAME: the kept corpus and every crash reproducer run in `make test`
# too, without libFuzzer.
set(OBSCURA_FUZZ_TARGETS scene_loader obj_loader builtin_params args frame)
set(_fuzz_libs_scene_loader obscura::scene)
set(_fuzz_libs_obj_loader obscura::scene)
set(_fuzz_libs_builtin_params obscura::scene)
set(_fuzz_libs_args obscura::cli)
set(_fuzz_libs_frame obscura::frame)
foreach(t IN LISTS OBSCURA_FUZZ_TARGETS)
  if(OBSCURA_FUZZ)
    add_executable(fuzz_${t} fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ${_fuzz_libs_${t}} obscura::flags)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
  if(OBSCURA_BUILD_TESTS)
    add_executable(fuzz_replay_${t} fuzz_${t}.cpp replay_main.cpp)
    target_link_libraries(fuzz_replay_${t} PRIVATE ${_fuzz_libs_${t}} obscura::flags)
    add_test(NAME FuzzReplay.${t} COMMAND fuzz_replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
             ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(FuzzReplay.${t} PROPERTIES TIMEOUT 600)
  endif()
endforeach()
