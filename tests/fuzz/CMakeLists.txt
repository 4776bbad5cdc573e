# libFuzzer target for the scene loader (issue 7). Configured only with -DOBSCURA_FUZZ=ON and clang,
# in its own build folder (`make fuzz` uses build-fuzz): every Obscura target is then compiled with
# coverage instrumentation and ASan + UBSan (see the top-level CMakeLists.txt), and this one links
# libFuzzer's main.
add_executable(fuzz_scene_loader fuzz_scene_loader.cpp)
target_link_libraries(fuzz_scene_loader PRIVATE obscura_scene obscura_flags)
target_link_options(fuzz_scene_loader PRIVATE -fsanitize=fuzzer,address,undefined)
