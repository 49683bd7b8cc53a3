# The viewer's and label page's JavaScript (web/src: three.js, bundled by esbuild) is built here and
# embedded into pointmaml_base as a generated source, so the binary writes self-contained pages;
# and their browser tests (headless Chromium driven by puppeteer-core) are registered with ctest.
# npm packages are pinned by web/package-lock.json and installed into the build folder (npm ci).
find_program(PM_NODE node)
find_program(PM_NPM npm)
if(NOT PM_NODE OR NOT PM_NPM)
  message(FATAL_ERROR "pointmaml: expected node and npm (the viewer's JavaScript is bundled at build time), "
                      "got node='${PM_NODE}' npm='${PM_NPM}'; run: bash scripts/install-deps.sh")
endif()

set(PM_WEB_BUILD ${CMAKE_BINARY_DIR}/web)
file(MAKE_DIRECTORY ${PM_WEB_BUILD})
file(GLOB PM_WEB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/web/src/*.js)

add_custom_command(
  OUTPUT ${PM_WEB_BUILD}/npm-ci.stamp
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_SOURCE_DIR}/web/package.json ${CMAKE_SOURCE_DIR}/web/package-lock.json ${PM_WEB_BUILD}
  COMMAND ${PM_NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${PM_WEB_BUILD}/npm-ci.stamp
  WORKING_DIRECTORY ${PM_WEB_BUILD}
  DEPENDS ${CMAKE_SOURCE_DIR}/web/package.json ${CMAKE_SOURCE_DIR}/web/package-lock.json
  COMMENT "npm ci: three, esbuild, puppeteer-core (web/package-lock.json) into ${PM_WEB_BUILD}"
  VERBATIM)

# NODE_PATH: esbuild resolves web/src's imports from the build folder's node_modules.
add_custom_command(
  OUTPUT ${PM_WEB_BUILD}/bundle.js
  COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${PM_WEB_BUILD}/node_modules
          ${PM_WEB_BUILD}/node_modules/.bin/esbuild ${CMAKE_SOURCE_DIR}/web/src/main.js --bundle --minify
          --format=iife --target=es2020 --log-level=warning --outfile=${PM_WEB_BUILD}/bundle.js
  DEPENDS ${PM_WEB_BUILD}/npm-ci.stamp ${PM_WEB_SOURCES}
  COMMENT "esbuild: web/src → bundle.js"
  VERBATIM)

set(PM_WEB_BUNDLE_CPP ${CMAKE_BINARY_DIR}/generated/web_bundle.cpp)
add_custom_command(
  OUTPUT ${PM_WEB_BUNDLE_CPP}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/generated
  COMMAND ${PM_NODE} ${CMAKE_SOURCE_DIR}/web/embed.cjs ${PM_WEB_BUILD}/bundle.js ${PM_WEB_BUNDLE_CPP}
  DEPENDS ${PM_WEB_BUILD}/bundle.js ${CMAKE_SOURCE_DIR}/web/embed.cjs
  COMMENT "embedding bundle.js into web_bundle.cpp"
  VERBATIM)
target_sources(pointmaml_base PRIVATE ${PM_WEB_BUNDLE_CPP})

if(POINTMAML_TESTS)
  # Browser tests: each makes its own data with the CLI, opens the page in headless Chromium with
  # the network cut, and drives it as a user would; exit 77 (skipped) without /usr/bin/chromium.
  file(GLOB PM_WEB_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/web/test/*.test.cjs)
  foreach(t ${PM_WEB_TESTS})
    get_filename_component(_name ${t} NAME_WE)
    add_test(NAME web_${_name} COMMAND ${PM_NODE} ${t})
    set_tests_properties(web_${_name} PROPERTIES
      ENVIRONMENT "NODE_PATH=${PM_WEB_BUILD}/node_modules;PM_CLI=$<TARGET_FILE:pointmaml_main>;PM_WEB_SHOTS=${CMAKE_BINARY_DIR}/web/shots"
      SKIP_RETURN_CODE 77 TIMEOUT 180)
  endforeach()
endif()
