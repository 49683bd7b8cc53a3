// pointmaml.render (viz/render.h): a picture of a cloud as `pointmaml render` draws it, to a PNG;
// pointmaml.load_png reads one back as an array.
#include <algorithm>

#include "bindings.h"
#include "pointmaml/io/class_map.h"
#include "pointmaml/viz/image.h"
#include "pointmaml/viz/render.h"

namespace pointmaml::python {

void bind_viz(py::module_& m) {
  m.def(
      "render",
      [](const std::string& path, const Cloud& c, const std::string& color, const std::string& view,
         const py::object& pred, const std::vector<std::string>& class_names, int width, int height,
         const std::string& caption, bool cutaway, bool legend) {
        RenderOptions o;
        o.color = parse_color_mode(color);
        o.view = parse_view(view);
        o.width = width;
        o.height = height;
        o.caption = caption;
        o.cutaway = cutaway;
        o.legend = legend;
        o.threads = 0;
        const bool needs_pred = o.color == ColorMode::kPred || o.color == ColorMode::kError;
        PM_CHECK(!needs_pred || !pred.is_none(), "render: color='", color,
                 "' needs a prediction per point; pass pred (e.g. a Segmentation's label)");
        std::vector<int32_t> p;
        if (needs_pred) {
          const auto a = pred.cast<py::array_t<int32_t, py::array::c_style | py::array::forcecast>>();
          PM_CHECK(a.ndim() == 1 && a.shape(0) == c.room.size(), "render: expected pred of [", c.room.size(),
                   "] labels (one per point of the cloud), got ", a.ndim() == 1 ? a.shape(0) : -1,
                   a.ndim() == 1 ? "" : " (not one-dimensional)");
          p.assign(a.data(), a.data() + a.shape(0));
        }
        const std::vector<std::string> names = !class_names.empty() ? class_names : label_names_of(c.room);
        int drawn[2] = {0, 0};
        {
          py::gil_scoped_release free;
          const Image img = render_cloud(c.room, needs_pred ? &p : nullptr, names, o);
          save_png(path, img);
          drawn[0] = img.width;
          drawn[1] = img.height;
        }
        return py::make_tuple(drawn[0], drawn[1]);
      },
      py::arg("path"), py::arg("cloud"), py::kw_only(), py::arg("color") = "rgb", py::arg("view") = "oblique",
      py::arg("pred") = py::none(), py::arg("class_names") = std::vector<std::string>(), py::arg("width") = 800,
      py::arg("height") = 600, py::arg("caption") = "", py::arg("cutaway") = true, py::arg("legend") = true,
      "Draws the cloud as `pointmaml render` does (color: rgb, label, pred or error; view: top, oblique, front or "
      "side; pred: one label per point for pred/error; class_names: the legend's, default the cloud's own) and "
      "writes it as a PNG; returns (width, height).");
  m.def(
      "load_png",
      [](const std::string& path) {
        Image img;
        {
          py::gil_scoped_release free;
          img = load_png(path);
        }
        py::array_t<uint8_t> a(
            {static_cast<py::ssize_t>(img.height), static_cast<py::ssize_t>(img.width), static_cast<py::ssize_t>(3)});
        std::copy(img.pixels.begin(), img.pixels.end(), a.mutable_data());
        return a;
      },
      py::arg("path"), "A PNG as an [height, width, 3] uint8 array (RGB, transparency on white).");
}

}  // namespace pointmaml::python
