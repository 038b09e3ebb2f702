#pragma once
// Private to vision/: the flow methods on cv::Mat (BGR CV_8UC3 in, CV_32FC2 out) and the
// conversions to the public FlowField, for measure.cpp which already holds cv::Mat images.
#include <opencv2/core.hpp>

#include "tf/vision/optical_flow.hpp"

namespace tf::vision::detail {

cv::Mat compute_flow_mat(const cv::Mat& ref_bgr, const cv::Mat& img_bgr, const FlowOptions& options,
                         FlowReport* report, const sim::ProgressFn& progress);
cv::Mat to_mat(const FlowField& flow);
// The grey image the methods see: luminance with its local mean removed and local contrast
// scaled to one (Gaussian window sigma_px), as 8-bit 128 + 40 z.
cv::Mat normalised_grey(const cv::Mat& bgr, double sigma_px);
FlowField from_mat(const cv::Mat& flow);

}  // namespace tf::vision::detail
