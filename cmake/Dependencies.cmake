# Every dependency comes from a Debian 12 package (scripts/setup installs them).
find_package(Threads REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(TinyGLTF CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(Eigen3 CONFIG REQUIRED)
find_package(spectra CONFIG REQUIRED)
find_package(Qhull CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
# PNG and JPEG (textures, thumbnails) directly; OpenImageIO only in libvantage_oiio.so.
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)

# OpenImageIO's config names /usr/include/opencv4, which exists only with libopencv-dev.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
  if(dirs)
    list(FILTER dirs EXCLUDE REGEX "opencv4")
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
  endif()
endforeach()

# 3MF: lib3mf 1.8.1 (its C interface) and zlib, which bounds what a 3MF's zip entries inflate to.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIB3MF REQUIRED IMPORTED_TARGET GLOBAL lib3MF)
find_package(ZLIB REQUIRED)

find_package(OpenSSL REQUIRED)  # SHA-256, base64 and constant-time compares in api/ and server/
# server/'s libraries are in every build (the HTTP fuzz target); its command line is not.
find_package(spdlog CONFIG REQUIRED)
# Debian's cpp-httplib is compiled with OpenSSL, zlib and brotli: its pkg-config flags carry
# the matching CPPHTTPLIB_* macros (DEPENDENCIES.md trap 4).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET GLOBAL hiredis)  # the scale-out queue
if(NOT VANTAGE_ENGINE_ONLY AND NOT VANTAGE_FUZZ)
  find_package(CLI11 CONFIG REQUIRED)
  if(VANTAGE_BENCH)
    find_package(benchmark CONFIG REQUIRED)
  endif()
endif()
find_package(GTest CONFIG REQUIRED)
