# study: `obscura study`, error against time of every AO method against the ray-traced reference.
add_library(obscura_study STATIC study.cpp study.h)
target_link_libraries(obscura_study PUBLIC obscura_frame PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
