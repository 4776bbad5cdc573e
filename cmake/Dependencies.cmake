# Every dependency is a Debian 12 package found through its CMake config (see README, "Build").
find_package(TBB CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
# Debian's OpenImageIO config lists /usr/include/opencv4, which exists only with libopencv-dev;
# drop it, or generation fails for every target that links OpenImageIO.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
list(FILTER _oiio_inc EXCLUDE REGEX "opencv4")
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc}")
if(OBSCURA_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  # xxHash (libxxhash-dev) has no CMake config, only pkg-config: the golden hashes' XXH3-64.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
endif()
if(OBSCURA_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
endif()
