# inspect: the self-contained HTML inspector page (--inspect). page.html is the page's template,
# embedded at configure time as a string (re-run when it changes); zlib deflates the planes.
find_package(ZLIB REQUIRED)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/page.html OBSCURA_INSPECTOR_PAGE)
configure_file(page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/page.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS page.html)
add_library(obscura_inspect STATIC inspector.cpp ${CMAKE_CURRENT_BINARY_DIR}/page.cpp)
add_library(obscura::inspect ALIAS obscura_inspect)
target_link_libraries(obscura_inspect PUBLIC obscura::frame nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB TBB::tbb obscura::flags)
