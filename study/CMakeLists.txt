# study: `obscura study`, error against time of every AO method against the ray-traced reference.
# study.cpp: the sweep; study_report.cpp: its writers (CSV, JSON, SVG, HTML).
add_library(obscura_study STATIC study.cpp study_report.cpp study.h)
add_library(obscura::study ALIAS obscura_study)
target_link_libraries(obscura_study PUBLIC obscura::frame nlohmann_json::nlohmann_json PRIVATE TBB::tbb)
