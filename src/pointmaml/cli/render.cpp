// pointmaml render IN --out PNG: a picture of a point cloud coloured by rgb, labels, a prediction
// or its errors.
#include "pointmaml/viz/render.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "pointmaml/cli/command.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/data/levelling.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/io/cloud_io.h"
#include "pointmaml/io/npy.h"

namespace {

using namespace pointmaml;

struct Opts {
  std::string in, out, pred_path, class_map, labels_path, up = "auto";
  std::string color = to_string(RenderOptions{}.color);
  std::string view = to_string(RenderOptions{}.view);
  std::string size = std::to_string(RenderOptions{}.width) + "x" + std::to_string(RenderOptions{}.height);
  bool ortho = !RenderOptions{}.perspective;
  bool no_legend = !RenderOptions{}.legend;
  bool no_cutaway = !RenderOptions{}.cutaway;
  bool no_shading = !RenderOptions{}.shading;
  RenderOptions render;
};

void parse_size(const std::string& s, int& w, int& h) {
  const size_t x = s.find_first_of("xX");
  auto number = [&](const std::string& part, int& v) {
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    return r.ec == std::errc() && r.ptr == part.data() + part.size() && !part.empty();
  };
  PM_CHECK(x != std::string::npos && number(s.substr(0, x), w) && number(s.substr(x + 1), h),
           "--size: expected WIDTHxHEIGHT in pixels (e.g. 800x600), got '", s, "'");
}

// An integral label from a float value, or Error naming where.
int32_t integral_label(double v, const std::string& where) {
  PM_CHECK(std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 2147483648.0, where,
           ": expected an integer class index, got ", v);
  return static_cast<int32_t>(v);
}

template <typename T>
void copy_column(const NpyArray& a, int64_t rows, int64_t cols, int64_t col, std::vector<int32_t>& out,
                 const std::string& path) {
  out.resize(static_cast<size_t>(rows));
  for (int64_t i = 0; i < rows; ++i) {
    T v;
    std::memcpy(&v, a.bytes.data() + (i * cols + col) * static_cast<int64_t>(sizeof(T)), sizeof(T));
    out[static_cast<size_t>(i)] = integral_label(static_cast<double>(v), cat(path, ": row ", i));
  }
}

// Per-point labels: .npy [P] / [P,1] (any integer or float dtype), a [P,7] room (its label
// column), or text with one integer per line.
std::vector<int32_t> read_labels(const std::string& path) {
  std::vector<int32_t> out;
  if (path.size() >= 4 && path.compare(path.size() - 4, 4, ".npy") == 0) {
    const NpyArray a = read_npy(path);
    int64_t rows = 0, cols = 1, col = 0;
    if (a.shape.size() == 1) {
      rows = a.shape[0];
    } else if (a.shape.size() == 2 && (a.shape[1] == 1 || a.shape[1] == 7)) {
      rows = a.shape[0], cols = a.shape[1], col = cols - 1;
    } else {
      std::string shape;
      for (const auto d : a.shape) shape += (shape.empty() ? "" : ",") + std::to_string(d);
      fail(cat(path, ": expected per-point labels of shape [P], [P,1] or a [P,7] room, got [", shape, "]"));
    }
    const std::string& t = a.dtype;
    if (t == "|u1")
      copy_column<uint8_t>(a, rows, cols, col, out, path);
    else if (t == "|i1")
      copy_column<int8_t>(a, rows, cols, col, out, path);
    else if (t == "<u2")
      copy_column<uint16_t>(a, rows, cols, col, out, path);
    else if (t == "<i2")
      copy_column<int16_t>(a, rows, cols, col, out, path);
    else if (t == "<u4")
      copy_column<uint32_t>(a, rows, cols, col, out, path);
    else if (t == "<i4")
      copy_column<int32_t>(a, rows, cols, col, out, path);
    else if (t == "<u8")
      copy_column<uint64_t>(a, rows, cols, col, out, path);
    else if (t == "<i8")
      copy_column<int64_t>(a, rows, cols, col, out, path);
    else if (t == "<f4")
      copy_column<float>(a, rows, cols, col, out, path);
    else if (t == "<f8")
      copy_column<double>(a, rows, cols, col, out, path);
    else
      fail(cat(path, ": expected integer or float labels, got dtype ", t));
    return out;
  }
  const std::string text = read_file(path);
  size_t pos = 0;
  int line = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++line;
    std::string s = text.substr(pos, end - pos);
    pos = end + 1;
    const size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
    if (a == std::string::npos) continue;  // blank line
    s = s.substr(a, b - a + 1);
    int32_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec == std::errc() && r.ptr == s.data() + s.size()) {
      out.push_back(v);
      continue;
    }
    char* stop = nullptr;
    const double d = std::strtod(s.c_str(), &stop);
    PM_CHECK(stop == s.c_str() + s.size(), path, ":", line, ": expected one integer label per line, got '", s, "'");
    out.push_back(integral_label(d, cat(path, ":", line)));
  }
  return out;
}

void run(Opts& o) {
  RenderOptions r = o.render;
  r.color = parse_color_mode(o.color);
  r.view = parse_view(o.view);
  parse_size(o.size, r.width, r.height);
  r.perspective = !o.ortho;
  r.legend = !o.no_legend;
  r.cutaway = !o.no_cutaway;
  r.shading = !o.no_shading;
  r.threads = cli::global().threads;
  const bool needs_pred = r.color == ColorMode::kPred || r.color == ColorMode::kError;
  PM_CHECK(!needs_pred || !o.pred_path.empty(), "render: --color ", o.color,
           " needs a prediction per point; pass --pred FILE (.npy or text, one label per point)");
  if (!needs_pred && !o.pred_path.empty()) {
    log::warn("render: --pred is used by --color pred or error only; drawing --color {}", o.color);
  }

  CloudReadOptions read;
  read.labels_path = o.labels_path;
  // The renderer skips non-finite points itself; keeping the rows keeps them aligned with --pred.
  read.drop_non_finite = false;
  Room room = read_cloud(o.in, read);
  level_scan(room, parse_up_axis(o.up), o.in);  // as segment sees it; the rows (and --pred) stay
  std::vector<int32_t> pred;
  if (needs_pred) {
    pred = read_labels(o.pred_path);
    PM_CHECK(static_cast<int64_t>(pred.size()) == room.size(), o.pred_path, ": expected one label per point of ", o.in,
             " (", room.size(), "), got ", pred.size());
  }
  const std::vector<std::string> names =
      !o.class_map.empty() ? ClassMap::load(o.class_map).names() : label_names_of(room);
  const Image img = render_cloud(room, needs_pred ? &pred : nullptr, names, r);
  save_png(o.out, img);
  log::info("wrote {}: {}x{}, {} points, {} view, {} colours", o.out, img.width, img.height, room.size(), o.view,
            o.color);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<Opts>();
  app.add_option("IN", o->in, "input cloud (.npy .ply .pcd .txt .xyz .csv .pts .bin)")->required();
  app.add_option("--out,-o", o->out, "output picture (.png)")->required();
  app.add_option("--up", o->up, kUpAxisHelp)->capture_default_str()->check(CLI::IsMember(up_axis_names()));
  app.add_option("--color", o->color, "colours: rgb, label (ground truth), pred (--pred), error (pred vs label)")
      ->capture_default_str();
  app.add_option("--pred", o->pred_path, "per-point predicted labels: .npy [P] (int or float) or text, one per line");
  app.add_option("--labels", o->labels_path,
                 "per-point ground-truth labels from another file (.bin int64, .label, .txt)");
  app.add_option("--class-map", o->class_map,
                 "class-map file naming the classes (default: the file's own names, else S3DIS's 13 for labels below "
                 "13, else class 0, class 1, …)");
  app.add_option("--view", o->view, "camera: top, oblique, front, side")->capture_default_str();
  app.add_flag("--ortho", o->ortho, "orthographic projection instead of perspective")->capture_default_str();
  app.add_option("--size", o->size, "picture size WIDTHxHEIGHT in pixels")->capture_default_str();
  app.add_option("--point-size", o->render.point_size, "splat size in pixels (0: from the point density)")
      ->capture_default_str();
  app.add_option("--caption", o->render.caption, "text under the picture");
  app.add_flag("--no-legend", o->no_legend, "no class legend")->capture_default_str();
  app.add_flag("--no-cutaway", o->no_cutaway, "keep the ceiling and the walls facing the camera")
      ->capture_default_str();
  app.add_flag("--no-shading", o->no_shading, "flat colours (no darkening at depth edges)")->capture_default_str();
  app.callback([o] { run(*o); });
}

const pointmaml::cli::Registrar reg("render", "draw a point cloud to PNG (rgb, labels, prediction or errors)", setup);

}  // namespace
