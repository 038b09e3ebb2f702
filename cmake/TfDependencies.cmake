# Finds every third-party dependency. A missing one stops the configure step with the
# Debian package that provides it, so `apt-get install` is the whole fix.
# scripts/setup installs the same list (scripts/debian-packages.txt).
find_package(PkgConfig REQUIRED)

macro(tf_missing what package)
  message(FATAL_ERROR "${what} was not found. Install it with:  sudo apt-get install ${package}"
                      "  (or run scripts/setup, which installs every package the build needs)")
endmacro()

macro(tf_find_config name package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    tf_missing(${name} ${package})
  endif()
endmacro()

macro(tf_find_pkgconfig prefix module package)
  pkg_check_modules(${prefix} QUIET IMPORTED_TARGET ${module})
  if(NOT ${prefix}_FOUND)
    tf_missing(${module} ${package})
  endif()
endmacro()

tf_find_config(Eigen3 libeigen3-dev 3.4 NO_MODULE)
tf_find_config(embree libembree-dev 3)
tf_find_config(OpenCV "libopencv-dev libopencv-contrib-dev"
               COMPONENTS core imgproc imgcodecs video calib3d aruco optflow mcc features2d flann ximgproc)
tf_find_config(apriltag libapriltag-dev)
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
tf_find_config(CGAL libcgal-dev)
tf_find_config(TBB libtbb-dev)
tf_find_config(GTest "libgtest-dev libgmock-dev")
tf_find_config(nlohmann_json nlohmann-json3-dev)
tf_find_config(CLI11 libcli11-dev)
tf_find_config(spdlog libspdlog-dev)
tf_find_config(SQLite3 libsqlite3-dev)
tf_find_config(assimp libassimp-dev)
tf_find_config(PNG libpng-dev)
tf_find_pkgconfig(HTTPLIB cpp-httplib libcpp-httplib-dev)
tf_find_pkgconfig(CAIRO cairo libcairo2-dev)
tf_find_pkgconfig(MODBUS libmodbus libmodbus-dev)
tf_find_pkgconfig(GPIOD libgpiod libgpiod-dev)
tf_find_pkgconfig(SERIALPORT libserialport libserialport-dev)

# stb_image reads the TGA/PSD/GIF textures OpenCV 4.6 cannot (the Collada duck's duckCM.tga).
find_path(STB_INCLUDE_DIR stb/stb_image.h)
if(NOT STB_INCLUDE_DIR)
  tf_missing("stb_image (stb/stb_image.h)" libstb-dev)
endif()
add_library(tf_stb INTERFACE)
target_include_directories(tf_stb SYSTEM INTERFACE ${STB_INCLUDE_DIR})

# CHOLMOD ships no CMake config on Debian 12.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
if(NOT CHOLMOD_INCLUDE_DIR OR NOT CHOLMOD_LIBRARY)
  tf_missing("CHOLMOD (SuiteSparse)" libsuitesparse-dev)
endif()
add_library(tf_cholmod INTERFACE)
target_include_directories(tf_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(tf_cholmod INTERFACE ${CHOLMOD_LIBRARY})

# The daemon hashes passwords (PBKDF2), API keys and uploads (SHA-256) with OpenSSL's libcrypto.
tf_find_config(OpenSSL libssl-dev)
