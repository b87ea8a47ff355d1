#pragma once
/// The whole analysis of one segment scan: preprocess, planes, end faces,
/// contours and corners of both end faces.

#include "engine/contours/AlphaShape.h"
#include "engine/contours/ContourSample.h"
#include "engine/contours/RasterContour.h"
#include "engine/core/Cloud.h"
#include "engine/core/Execution.h"
#include "engine/core/FaceSide.h"
#include "engine/core/Geometry.h"
#include "engine/core/HeightGrid.h"
#include "engine/core/Progress.h"
#include "engine/corners/ExtremumCorners.h"
#include "engine/corners/LineFitCorners.h"
#include "engine/planes/EndFaces.h"
#include "engine/preprocess/Denoise.h"
#include "engine/preprocess/VoxelDownsample.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::engine {

enum class ContourMethod { MultiscaleAlpha, Alpha, Raster };
enum class CornerMethod { LineFit, Extremum };

/// Every stage's own parameters; the seed and thread count come apart, as Execution.
struct AnalysisParams {
  ContourMethod contour_method = ContourMethod::MultiscaleAlpha;
  CornerMethod corner_method = CornerMethod::LineFit;
  /// Scans with fewer points are refused as tiny.
  std::size_t min_points = 1000;
  /// Denoise (ground, supports, clutter, outliers) before the end faces.
  bool denoise = true;
  /// The voxel grid the denoising runs on; its verdict is mapped back to every input point.
  /// Its leaf is min_leaf_mm (20 mm) raised from the measured density until the surfaces fill
  /// at most max_voxels voxels (leafForVoxelBudget), so that denoising costs the same at 1M
  /// and 100M points; max_voxels 0 denoises at min_leaf_mm whatever the density (the paper's
  /// route, for comparison). With a raised leaf, voxels holding under min_typical_share of a
  /// typical voxel's points are dropped before denoising (VoxelParams): a dense scan's
  /// outliers.
  LeafBudgetParams voxel;
  /// Ground, supports, clutter and outliers (its seed and threads: Execution's).
  DenoiseParams denoising;
  /// The axis, side walls and both end faces (its seeds and threads: Execution's). Its
  /// axis.up_hint is the segment's up direction in the scan frame, if known (zero: none):
  /// only a segment lying on its side needs it, its shape cannot tell which end is upper.
  EndFaceParams faces;
  /// The contours run on a grid sample of the face at contour_sample.cell_mm (one point per
  /// cell, the rim's own points at the edge), so that a dense face costs what its area sets;
  /// a cell of 0 contours every face point.
  ContourSampleParams contour_sample;
  /// Parameters of each contour method (ContourMethod).
  MultiscaleAlphaParams multiscale;
  AlphaShapeParams alpha;
  RasterContourParams raster;
  /// Parameters of each corner method (CornerMethod).
  LineFitParams line_fit;
  ExtremumParams extremum;
  /// Face points kept per face for pictures (FaceAnalysis::sample_mm), evenly spread.
  std::size_t face_sample_points = 20000;
  /// Cell of each face's height grid (FaceAnalysis::height_grid), mm: the flatness, the
  /// seating contact and the gap map are figured per cell of this size.
  double height_grid_cell_mm = 100.0;
};

/// Time spent in one stage and the points it took and gave.
struct StageTiming {
  std::string stage;
  double elapsed_ms = 0.0;
  std::size_t points_in = 0;
  std::size_t points_out = 0;
  /// CPU time of the whole process during the stage (all threads; other work of the process
  /// counts too), ms.
  double cpu_ms = 0.0;
  /// The process's peak resident set at the end of the stage (a high-water mark since the
  /// process started, so the first stage that reaches it shows it), MiB.
  double peak_rss_mib = 0.0;
  /// Points the stage's searches, fits and triangulations ran on (bounded by the section and
  /// the scanner, not by the face's density); linear labelling passes are not counted.
  std::size_t points_used = 0;
};

/// One end face: its plane, plan frame, contour and corners.
struct FaceAnalysis {
  FaceSide side = FaceSide::Upper;
  Plane plane;
  FaceFrame frame;
  std::size_t face_points = 0;
  /// Contour in the plan frame: outer and inner boundaries.
  std::string contour_method;
  std::vector<Ring> rings;
  std::size_t boundary_points = 0;
  double outer_length_mm = 0.0;
  /// Section size along the frame's x and y axes, mm.
  double length_mm = 0.0;
  double width_mm = 0.0;
  std::string corner_method;
  Corners corners{};
  std::vector<std::string> warnings;
  /// At most AnalysisParams::face_sample_points of the face's points, plan frame, mm; for
  /// pictures only (float is ample at their scale), so no report carries them.
  std::vector<Eigen::Vector2f> sample_mm;
  /// Heights of ALL the face's points above `plane` (along its normal), per cell of the plan
  /// frame (AnalysisParams::height_grid_cell_mm); only occupied cells.
  HeightGrid height_grid;
};

struct ScanAnalysis {
  std::size_t input_points = 0;
  std::size_t kept_points = 0;    ///< after denoising
  double removed_fraction = 0.0;  ///< share of points removed as noise and clutter
  double denoise_leaf_mm = 0.0;   ///< voxel leaf the denoising ran on (0: no denoising)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< segment axis, pointing up
  std::optional<FaceAnalysis> upper;
  std::optional<FaceAnalysis> lower;
  std::vector<StageTiming> timings;
  std::vector<std::string> warnings;
};

/// Analyses one segment scan. Throws Error when the scan has no usable end face
/// (a missing one of the two is a warning), or when `progress` asks to cancel.
[[nodiscard]] ScanAnalysis analyzeScan(const Cloud& cloud, const AnalysisParams& params,
                                       const Execution& execution, const ProgressFn& progress = {});
/// The same, consuming the cloud: the points denoising removes are dropped from it in place
/// (no copy of the kept points), and it is left holding the kept points. For callers that
/// read a scan only to analyse it.
[[nodiscard]] ScanAnalysis analyzeScan(Cloud&& cloud, const AnalysisParams& params,
                                       const Execution& execution, const ProgressFn& progress = {});

}  // namespace towerscan::engine
