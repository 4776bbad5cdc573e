# cli: the command line's one flag reader (args.h) and one set of checks (checks.h), and each
# subcommand's flags read into its settings struct (render and plan, study, profile). The obscura
# executable and the Python module's option checks both link it.
add_library(obscura_cli STATIC checks.cpp render_options.cpp render_command.cpp study_command.cpp profile_command.cpp)
add_library(obscura::cli ALIAS obscura_cli)
target_link_libraries(obscura_cli PUBLIC obscura::frame obscura::study obscura::profile PRIVATE obscura::flags)
