# apps: the obscura command line.
add_executable(obscura obscura.cpp profile.cpp)
target_link_libraries(obscura PRIVATE obscura_frame obscura_report obscura_study nlohmann_json::nlohmann_json TBB::tbb)
