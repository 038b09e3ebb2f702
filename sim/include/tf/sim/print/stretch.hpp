#pragma once
// Ink on a stretched sheet (docs/print-image.md): the toner transferred onto the flat sheet is
// stretched with it, so where a piece of sheet grows by the area ratio r = formed area / flat
// area its toner layer is r times thinner and its colour lighter. The stretch map gives r per
// print pixel; the optional compensation darkens the print ahead of forming.
//
// Compensation model (Beer-Lambert): a toner layer of optical density D reflects 10^-D of the
// light; density is proportional to the layer's thickness, so forming turns D into D / r. To
// land at D after forming, print D * r: in linear reflectance R (sRGB decoded) per channel,
// R_print = R^r. Bounded twice: r is capped at max_ratio (beyond it the sheet is so thin that
// the part is no longer usable there anyway), and no channel is driven beyond the printer's
// saturated density d_max (10^-d_max reflectance): a channel already that dark is left as it
// is, one that would need more stops at d_max and counts as saturated. Unprinted white
// (R = 1, no toner) stays white: compensation never adds toner where there is none.
#include <cstdint>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/print/invert.hpp"

namespace tf::sim {

struct StretchMap {
  PrintGeometry geometry;
  std::vector<float> ratio;  // per print pixel (row-major): formed / flat area of the sheet
                             // triangle under the pixel centre; 0 where no triangle is
  double max_ratio = 0;
  double mean_ratio_on_model = 0;  // over `covered` pixels when given to stretch_map, else 0
};

// Throws tf::sim::Error for an inconsistent sheet. `covered` (optional, one per pixel) only
// feeds mean_ratio_on_model.
StretchMap stretch_map(const SheetCorrespondence& sheet, const PrintGeometry& g,
                       const std::vector<std::uint8_t>& covered = {});

// The map as a picture: the sheet seen from above (unmirrored), OpenCV's turbo colours from
// 1 (no stretch) up to the largest ratio, grey where there is no sheet, and a labelled legend
// bar on the right. `width_px`: the sheet part's width (the map is resampled to it).
Image render_stretch_map(const StretchMap& map, int width_px = 900);

struct StretchCompensationOptions {
  double max_ratio = 3.0;  // r above this is treated as this
  double d_max = 1.6;      // saturated toner density (optical density of a solid colour laser fill)
};

struct StretchCompensationReport {
  long long pixels_changed = 0;
  long long saturated_channels = 0;  // channels that reached d_max before full compensation
  double largest_change = 0;         // largest sRGB change of a channel, in [0,1]
};

// Darkens `image` in place where `printed` is 1 (model pixels that get toner: covered and not
// clear). Throws tf::sim::Error when the sizes do not match the map or the options are not
// max_ratio >= 1, d_max > 0.
StretchCompensationReport compensate_stretch(Image& image, const std::vector<std::uint8_t>& printed,
                                             const StretchMap& map, const StretchCompensationOptions& options = {});

// The compensation of one channel value (sRGB in [0,1]) for area ratio r: what the formulas
// above give, exposed so that tests and the docs can state what it does to a colour.
double compensated_channel(double srgb, double r, const StretchCompensationOptions& options, bool* saturated = nullptr);

}  // namespace tf::sim
