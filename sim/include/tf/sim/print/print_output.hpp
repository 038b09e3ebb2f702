#pragma once
// Writing the print image the way a printer needs it: a PNG that carries its resolution (the
// pHYs chunk, pixels per metre, which OpenCV's writer leaves out), a PDF page of the sheet's
// exact physical size (cairo) so that "print at 100 %" gives a 1:1 print, and the mirror
// image for transfer papers that are printed face down.
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// Left-right mirror in place (column c <-> width-1-c): what a face-down transfer paper needs.
void mirror_horizontally(Image& image);

// 8-bit RGB PNG through libpng with a pHYs chunk of `dpi` (stored as pixels per metre, rounded)
// and an sRGB chunk (perceptual intent, with the matching gAMA and cHRM for older readers), so
// printer drivers and colour-managed viewers take the pixels as sRGB at their physical size.
// Throws tf::sim::Error naming the path when the image is empty, dpi <= 0, or the file
// cannot be written.
void write_png_with_dpi(const Image& image, double dpi, const std::string& path);

// The resolution a PNG declares in its pHYs chunk, in dots per inch; 0 when it has none.
// Throws tf::sim::Error naming the path when it is not a readable PNG.
double read_png_dpi(const std::string& path);

// Whether a PNG carries the sRGB chunk. Throws like read_png_dpi.
bool read_png_is_srgb(const std::string& path);

// The PDF page around the sheet: the sheet itself (sheet_width_mm x sheet_length_mm, the
// image centred on it at its DPI) with a margin on every side that holds the crop marks (outside
// the sheet, so none lands on the part) and lines of text: `top_text` above the sheet (the side
// away from the operator), `bottom_text` below it (the operator's side).
struct PrintPdfLayout {
  double sheet_width_mm = 0;
  double sheet_length_mm = 0;
  double margin_mm = 15.0;
  std::vector<std::string> top_text;
  std::vector<std::string> bottom_text;
};
constexpr double kCropMarkGapMm = 2.0;     // from the sheet corner to the mark's start
constexpr double kCropMarkLengthMm = 10.0;
constexpr double kCropMarkWidthMm = 0.2;

// One PDF page of (sheet + 2 margin) in points (mm / 25.4 * 72) with the image at `dpi` (one
// pixel = 25.4 / dpi mm) centred on the sheet, so a print at 100 % scale is 1:1; the crop marks
// continue the sheet's edges into the margin. Throws tf::sim::Error naming the path when the
// layout is not positive or cairo cannot write it.
void write_print_pdf(const Image& image, double dpi, const PrintPdfLayout& layout, const std::string& path);

// One A4 portrait page of text (the instruction sheet that goes beside the print): a title and
// lines, the font as large as fits the widest line (at most 3.2 mm). Throws tf::sim::Error
// naming the path when cairo cannot write it.
void write_text_page_pdf(const std::string& title, const std::vector<std::string>& lines, const std::string& path);

}  // namespace tf::sim
