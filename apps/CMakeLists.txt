# apps: the obscura command line; its flags are read in cli/.
add_subdirectory(cli)
add_executable(obscura obscura.cpp)
target_link_libraries(obscura PRIVATE obscura::cli obscura::frame obscura::report obscura::study obscura::profile nlohmann_json::nlohmann_json TBB::tbb)
