#pragma once
// The XML section of an E57 file (io/e57.h), parsed with libxml2 in the formats module
// (core/formats_module.h): what E57Reader calls through pointmaml_e57_xml()'s table. Errors come
// back as messages (empty: none), not as exceptions across the module's boundary.
#include <cstdint>
#include <string>

#include "pointmaml/io/e57.h"

namespace pointmaml {

struct E57Xml {
  /// The sizes of the types that cross (core/formats_module.h formats_module_table).
  static constexpr uint64_t kLayout =
      sizeof(E57Info) * 1000003ULL + sizeof(E57Scan) * 1009ULL + sizeof(E57Field) * 31ULL + sizeof(std::string);
  int abi;          // kFormatsModuleAbi of the module's build
  uint64_t layout;  // kLayout of the module's build
  /// Parses the `bytes` of XML at `xml` (of the file `path`) into info's guid, library_version,
  /// scans and images: Error text naming the element when it is malformed.
  std::string (*parse)(const uint8_t* xml, uint64_t bytes, const std::string& path, E57Info& info);
};

}  // namespace pointmaml

extern "C" const pointmaml::E57Xml* pointmaml_e57_xml();
