# tf::sim: meshes and their I/O, parameters, the forming simulation, print-image inversion,
# mold generation. CGAL stays inside the mold translation units, OpenCV inside the image I/O.
tf_library(tf_sim
  PUBLIC Eigen3::Eigen spdlog::spdlog
  PRIVATE embree TBB::tbb CGAL::CGAL assimp::assimp nlohmann_json::nlohmann_json
          opencv_core opencv_imgproc opencv_imgcodecs tf_stb tf_cholmod PkgConfig::CAIRO PNG::PNG)
