# report: what a rendered frame turns into (stats.json, the plan text, the output files), and the
# memory check before it; one implementation for the command line (apps/) and the Python module (python/).
add_library(obscura_report STATIC report.cpp report.h)
add_library(obscura::report ALIAS obscura_report)
target_link_libraries(obscura_report PUBLIC obscura::frame obscura::inspect nlohmann_json::nlohmann_json PRIVATE obscura::flags)
