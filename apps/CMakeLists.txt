# apps: the obscura command line.
add_executable(obscura obscura.cpp profile.cpp)
target_link_libraries(obscura PRIVATE obscura::frame obscura::report obscura::study nlohmann_json::nlohmann_json TBB::tbb)
