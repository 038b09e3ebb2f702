#pragma once
// Writing the print image the way a printer needs it: a PNG that carries its resolution (the
// pHYs chunk, pixels per metre, which OpenCV's writer leaves out), a PDF page of the sheet's
// exact physical size (cairo) so that "print at 100 %" gives a 1:1 print, and the mirror
// image for transfer papers that are printed face down.
#include <string>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// Left-right mirror in place (column c <-> width-1-c): what a face-down transfer paper needs.
void mirror_horizontally(Image& image);

// 8-bit RGB PNG through libpng with a pHYs chunk of `dpi` (stored as pixels per metre, rounded).
// Throws tf::sim::Error naming the path when the image is empty, dpi <= 0, or the file
// cannot be written.
void write_png_with_dpi(const Image& image, double dpi, const std::string& path);

// The resolution a PNG declares in its pHYs chunk, in dots per inch; 0 when it has none.
// Throws tf::sim::Error naming the path when it is not a readable PNG.
double read_png_dpi(const std::string& path);

// One PDF page of page_width_mm x page_height_mm (in points: mm / 25.4 * 72) with the image
// centred at `dpi` (one pixel = 25.4 / dpi mm), so a print at 100 % scale is 1:1. Throws
// tf::sim::Error naming the path when cairo cannot write it.
void write_print_pdf(const Image& image, double dpi, double page_width_mm, double page_height_mm,
                     const std::string& path);

}  // namespace tf::sim
