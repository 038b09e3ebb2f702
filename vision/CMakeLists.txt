# tf::vision: calibration pattern, AprilTags and registration, optical flow, scan flattening.
tf_library(tf_vision
  PUBLIC tf_sim
  PRIVATE ${OpenCV_LIBS} apriltag::apriltag CGAL::CGAL nlohmann_json::nlohmann_json)
