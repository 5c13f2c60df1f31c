# The dashboard is static: its files and the vendored uPlot, three.js, CesiumJS (the globe) and
# Swagger UI (the API reference at /docs/; from npm, installed by deploy/bootstrap.sh into
# web/node_modules) are copied to build/dashboard, which the server serves.
set(ORBITLAB_WEB_OUT ${CMAKE_BINARY_DIR}/dashboard)
set(UPLOT_DIST ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/uplot/dist)
set(THREE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/three)
set(SWAGGER_UI_DIST ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/swagger-ui-dist)
set(CESIUM_BUILD ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/cesium/Build/Cesium)
foreach(vendored ${UPLOT_DIST}/uPlot.iife.min.js ${THREE_DIR}/build/three.module.js ${SWAGGER_UI_DIST}/swagger-ui-bundle.js
                 ${CESIUM_BUILD}/Cesium.js)
  if(NOT EXISTS ${vendored})
    message(FATAL_ERROR "${vendored} is missing: run deploy/bootstrap.sh (it runs npm ci in web/)")
  endif()
endforeach()
set(WEB_SOURCES index.html app.js attitude_view.js globe_view.js plot_format.js style.css docs/index.html docs/docs.js)
set(WEB_OUTPUTS "")
foreach(file IN LISTS WEB_SOURCES)
  add_custom_command(OUTPUT ${ORBITLAB_WEB_OUT}/${file}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${file} ${ORBITLAB_WEB_OUT}/${file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  list(APPEND WEB_OUTPUTS ${ORBITLAB_WEB_OUT}/${file})
endforeach()
# three.module.js imports ./three.core.js; OrbitControls imports 'three' (the page's import map).
# land-110m.json (world-atlas: Natural Earth's 1:110m land as TopoJSON) and topojson-client draw
# the ground track's coastlines.
foreach(source ${UPLOT_DIST}/uPlot.iife.min.js ${UPLOT_DIST}/uPlot.min.css
               ${THREE_DIR}/build/three.module.js ${THREE_DIR}/build/three.core.js
               ${THREE_DIR}/examples/jsm/controls/OrbitControls.js
               ${SWAGGER_UI_DIST}/swagger-ui-bundle.js ${SWAGGER_UI_DIST}/swagger-ui.css
               ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/topojson-client/dist/topojson-client.min.js
               ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/world-atlas/land-110m.json)
  get_filename_component(file ${source} NAME)
  add_custom_command(OUTPUT ${ORBITLAB_WEB_OUT}/vendor/${file}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${ORBITLAB_WEB_OUT}/vendor/${file}
    DEPENDS ${source})
  list(APPEND WEB_OUTPUTS ${ORBITLAB_WEB_OUT}/vendor/${file})
endforeach()
# Each file is also stored gzipped (file.gz): the server sends that copy to clients that accept
# gzip, so three.core.js (1.5 MB) is never compressed per request. Rebuilt only when its file
# changes.
find_program(GZIP_EXECUTABLE gzip REQUIRED)
set(WEB_PACKED "")
foreach(output IN LISTS WEB_OUTPUTS)
  add_custom_command(OUTPUT ${output}.gz
    COMMAND ${GZIP_EXECUTABLE} -9 -n -k -f ${output}
    DEPENDS ${output})
  list(APPEND WEB_PACKED ${output}.gz)
endforeach()
# CesiumJS is ~400 files: copied as a tree, again only when its package changes (its version).
set(CESIUM_STAMP ${CMAKE_CURRENT_BINARY_DIR}/cesium.stamp)
add_custom_command(OUTPUT ${CESIUM_STAMP}
  COMMAND ${CMAKE_COMMAND} -DSOURCE=${CESIUM_BUILD} -DDESTINATION=${ORBITLAB_WEB_OUT}/vendor/cesium
          -DGZIP=${GZIP_EXECUTABLE} -DSTAMP=${CESIUM_STAMP} -P ${CMAKE_CURRENT_SOURCE_DIR}/copy_cesium.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/cesium/package.json ${CMAKE_CURRENT_SOURCE_DIR}/copy_cesium.cmake)
add_custom_target(orbitlab_web ALL DEPENDS ${WEB_OUTPUTS} ${WEB_PACKED} ${CESIUM_STAMP})
