# apps: the obscura command line; its flags are read in cli/.
add_subdirectory(cli)
add_executable(obscura obscura.cpp)
target_link_libraries(obscura PRIVATE obscura_cli obscura_frame obscura_report obscura_study obscura_profile nlohmann_json::nlohmann_json TBB::tbb)
