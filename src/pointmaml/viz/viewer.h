#pragma once
// The interactive viewer: a cloud in a self-contained HTML page (WebGL through three.js, bundled
// into the binary at build time: viz/web_bundle.h), to orbit, pan and zoom, colour by rgb /
// truth / prediction / errors / confidence, hide classes from the legend and click a point to read
// its label and confidence. The page needs no network and no file beside it.
//
// A cloud of more than `max_points` points is shown as a seeded uniform subset (its count on the
// page). The points travel in the page as base64 of little-endian typed arrays inside one JSON
// object (viewer_payload), not as JSON numbers: 20 bytes a point before base64, against ~40 as
// text.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pointmaml/core/config.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/io/room.h"
#include "pointmaml/viz/palette.h"

namespace pointmaml {

class HtmlReport;

/// A label value of the viewer's arrays that is no class (the cloud has no label for that point).
constexpr uint16_t kViewerNoLabel = 65535;

struct ViewerOptions {
  int64_t max_points = 1000000;  // points shown at most (WebGL draws a few million, pages grow 27 bytes a point)
  uint64_t seed = 0;             // of the subset drawn beyond max_points
  UpAxis up = UpAxis::kAuto;     // a cloud read from a file is levelled first (data/levelling.h), as segment sees it
};

/// What the page shows. index: [M] row of each shown point in the cloud; xyz: [M, 3] float32 minus
/// `center`; rgb: [M, 3] uint8 or empty; truth, pred: [M] class index or kViewerNoLabel, or empty;
/// confidence: [M] round(255 · c) or empty.
struct ViewerCloud {
  std::string name;
  int64_t total_points = 0;        // points of the cloud, shown or not
  std::array<double, 3> center{};  // box centre (cloud coordinates), subtracted from xyz
  std::array<double, 3> origin{};  // the cloud's origin (room.origin): scan coordinates = xyz + center + origin
  std::vector<uint32_t> index;
  std::vector<float> xyz;
  std::vector<uint8_t> rgb;
  std::vector<uint16_t> truth, pred;
  std::vector<uint8_t> confidence;
  std::vector<std::string> class_names;  // names of the label values
  std::vector<Rgb8> colors;              // [classes] palette_for(class_names)

  int64_t shown() const { return static_cast<int64_t>(index.size()); }
};

/// The rows shown of a cloud of n points: all of them when n <= max_points, else max_points rows
/// drawn uniformly without replacement from Rng(seed), ascending. Error when max_points < 1.
std::vector<int64_t> display_subset(int64_t n, int64_t max_points, uint64_t seed);

/// The viewer's cloud: `cloud`'s points, colour and labels (its truth), with the predicted labels
/// `pred` ([P] or null) and their `confidence` ([P] in [0, 1] or null). class_names: the names of
/// the label values (empty: the cloud's own, else S3DIS's 13). Error naming the array whose size
/// differs from the cloud's point count, or a confidence outside [0, 1].
ViewerCloud make_viewer_cloud(const Room& cloud, const std::vector<int32_t>* pred, const std::vector<float>* confidence,
                              const std::vector<std::string>& class_names, const ViewerOptions& options = {});

/// Reads a cloud (any format read_cloud reads) and optionally a prediction: what `pointmaml
/// segment` writes (SCAN.labels.ply: label and confidence per point, class names in its sidecar) or
/// a label file (.npy / .txt, one label per point). Error naming the file when the two disagree in
/// points.
ViewerCloud load_viewer_cloud(const std::string& cloud_path, const std::string& pred_path,
                              const ViewerOptions& options = {});

/// A segmented scan as `segment --out DIR` left it: DIR/SCAN.labels.ply with, when the
/// summary's input (DIR/SCAN.summary.json) still exists, the scan's own colour and truth.
ViewerCloud load_segmented_scan(const std::string& labels_ply, const ViewerOptions& options = {});

/// The page's data (see the header comment); the inverse of parse_viewer_payload.
Json viewer_payload(const ViewerCloud& cloud);
/// Error naming the field that is missing, of the wrong size or not base64.
ViewerCloud parse_viewer_payload(const Json& payload);

/// A whole page: title, a line on what is shown, the viewer.
std::string viewer_page(const ViewerCloud& cloud, const std::string& title);

/// Points a report's viewer shows at most: a report holds one viewer per segmented scan.
constexpr int64_t kReportViewerPoints = 300000;

/// The report's viewer of one segmented scan (a `segment` output SCAN.labels.ply), added beside the
/// scan's PNGs; other files are left alone (false).
bool add_segmented_scan_viewer(HtmlReport& report, const std::string& path, int64_t max_points = kReportViewerPoints);

}  // namespace pointmaml
