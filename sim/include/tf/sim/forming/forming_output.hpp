#pragma once
// What `thermoform simulate` writes, built from a FormingResult: the formed sheet as a mesh
// (for write_obj) and the JSON report. One place for both, so the CLI, the daemon and the
// benchmark write the same fields.
#include <string>

#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/params.hpp"

namespace tf::sim {

// The formed sheet in the MOLD file's coordinates (metres; write_obj writes millimetres) with
// the flat sheet's connectivity and, as texture coordinates, the flat position in millimetres
// relative to the sheet centre, raw: u = x_mm, v = y_mm (one UV per vertex, FUV = F).
Mesh formed_sheet_mesh(const FormingResult& result);

// The comment block written at the top of FORMED.obj (lines starting with '#').
std::string formed_obj_header(const FormingResult& result);

// Fraction of the non-clamped vertices glued to the mold or the base plate.
double contact_fraction(const FormingResult& result);

// The report: per-phase simulated time, steps, Newton iterations and wall time; thickness
// min / mean (area-weighted over the flat sheet) / max in mm; contact fraction; termination;
// where the time went; the parameters used. Pretty-printed JSON text.
std::string forming_report_json(const FormingResult& result, const Params& params,
                                const SimulationOptions& options, const std::string& mold_path);

// Writes FORMED.obj (header comment + write_obj). Throws Error naming the path on failure.
void write_formed_obj(const FormingResult& result, const std::string& path);

}  // namespace tf::sim
