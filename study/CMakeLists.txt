# study: `obscura study`, error against time of every AO method against the ray-traced reference.
add_library(obscura_study STATIC study.cpp study.h)
add_library(obscura::study ALIAS obscura_study)
target_link_libraries(obscura_study PUBLIC obscura::frame PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
