# tf::vision: calibration pattern, AprilTags and registration, optical flow, scan flattening.
# apriltag-utils holds image_u8_* (create/destroy of the detector's image type).
tf_library(tf_vision
  PUBLIC tf_sim
  PRIVATE ${OpenCV_LIBS} apriltag::apriltag apriltag::apriltag-utils CGAL::CGAL nlohmann_json::nlohmann_json)
