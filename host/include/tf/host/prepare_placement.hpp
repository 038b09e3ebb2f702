#pragma once
// Model-file coordinates and platform coordinates, for the files `thermoform prepare` writes
// and `thermoform invert` reads.
//
// prepare, mold and invert place a model the same way (tf::sim::place_on_platform with --up
// and --fit-mm: x' = s R x + t). The simulation and the inversion work on the platform
// (physical metres: the sheet's thickness and the contact gap are physical lengths); the
// formed sheet prepare writes (formed.obj) is mapped back into the MODEL file's own
// coordinates, so that it overlays the model in a viewer, as `thermoform simulate`'s
// FORMED.obj overlays its MOLD file. `thermoform invert --up A --fit-mm N` repeats the same
// placement on the model and applies it to FORMED.obj: the same place_on_platform call is
// the one source of the transform, nothing is stored twice.
#include <string>

#include "tf/host/prepare_print.hpp"
#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/mesh/placement.hpp"
#include "tf/sim/progress.hpp"

namespace tf::host {

// x' = s R x + t: model-file coordinates to the platform.
sim::Vertices to_platform(const sim::Placement& placement, const sim::Vertices& model_file);
// x = R^T (x' - t) / s: the platform back to model-file coordinates.
sim::Vertices to_model_file(const sim::Placement& placement, const sim::Vertices& platform);

// `thermoform invert`: loads FORMED.obj (the formed sheet in MODEL's file coordinates, flat
// positions in mm as UVs) and MODEL, places the model with `placement` and the formed sheet
// with the same transform, and lays out the print. With the default placement (z up, no fit)
// the transform is a translation of both, which changes nothing: FORMED.obj from `thermoform
// simulate` on the same file works as it is. Throws tf::sim::Error naming the file for bad
// input.
LaidOutPrint invert_formed_file(const std::string& formed_path, const std::string& model_path,
                                const sim::PlacementOptions& placement, const sim::Params& params,
                                const PrintLayoutOptions& options, const sim::ProgressFn& progress = {});

}  // namespace tf::host
