#pragma once
// The pages' JavaScript: web/src (three.js and the viewer/label widgets) bundled by esbuild at
// build time and compiled in (cmake/web.cmake generates the definition), so pages need no side
// files.
#include <string>

namespace pointmaml {

/// The bundle, safe to inline in a <script> element; it mounts every `script.pm-data` of a page.
const std::string& web_bundle_js();

}  // namespace pointmaml
