# profile: `obscura profile`, forward against deferred over light count and depth complexity.
# profile.cpp: the sweep; profile_report.cpp: its writers (CSV, JSON, SVG, HTML).
add_library(obscura_profile STATIC profile.cpp profile_report.cpp profile.h)
add_library(obscura::profile ALIAS obscura_profile)
target_link_libraries(obscura_profile PUBLIC obscura::frame PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
