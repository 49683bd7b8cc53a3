// node embed.cjs bundle.js out.cpp: the bundled JavaScript as a C++ string (viz/web_bundle.h), so
// that the binary writes self-contained pages without any file beside it.
'use strict';
const fs = require('fs');

const [input, output] = process.argv.slice(2);
if (!input || !output) {
  console.error('embed.cjs: expected arguments BUNDLE.js OUT.cpp');
  process.exit(2);
}
// Inside an inline <script>, "</script" would end the element: "<\/script" is the same JavaScript.
const js = fs.readFileSync(input, 'utf8').replace(/<\/(script)/gi, '<\\/$1');
const delim = 'pmjs';
if (js.includes(`)${delim}"`)) {
  console.error(`embed.cjs: ${input} contains the raw-string delimiter )${delim}"`);
  process.exit(1);
}
const parts = [];
for (let i = 0; i < js.length; i += 60000) parts.push(js.slice(i, i + 60000));
const out = [
  '// Generated at build time by web/embed.cjs from web/src (three.js bundled by esbuild); do not edit.',
  '#include "pointmaml/viz/web_bundle.h"',
  '',
  'namespace pointmaml {',
  '',
  'const std::string& web_bundle_js() {',
  '  static const std::string js = std::string()',
  ...parts.map((p) => `      + R"${delim}(${p})${delim}"`),
  '      ;',
  '  return js;',
  '}',
  '',
  '}  // namespace pointmaml',
  '',
].join('\n');
const tmp = `${output}.tmp`;
fs.writeFileSync(tmp, out);
fs.renameSync(tmp, output);
