# The dashboard is static: its files and the vendored uPlot (from npm, installed by
# deploy/bootstrap.sh into web/node_modules) are copied to build/dashboard, which the server serves.
set(ORBITLAB_WEB_OUT ${CMAKE_BINARY_DIR}/dashboard)
set(UPLOT_DIST ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/uplot/dist)
if(NOT EXISTS ${UPLOT_DIST}/uPlot.iife.min.js)
  message(FATAL_ERROR "uPlot is missing: run deploy/bootstrap.sh (it runs npm ci in web/)")
endif()
set(WEB_SOURCES index.html app.js style.css)
set(WEB_OUTPUTS "")
foreach(file IN LISTS WEB_SOURCES)
  add_custom_command(OUTPUT ${ORBITLAB_WEB_OUT}/${file}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${file} ${ORBITLAB_WEB_OUT}/${file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${file})
  list(APPEND WEB_OUTPUTS ${ORBITLAB_WEB_OUT}/${file})
endforeach()
foreach(file uPlot.iife.min.js uPlot.min.css)
  add_custom_command(OUTPUT ${ORBITLAB_WEB_OUT}/vendor/${file}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${UPLOT_DIST}/${file} ${ORBITLAB_WEB_OUT}/vendor/${file}
    DEPENDS ${UPLOT_DIST}/${file})
  list(APPEND WEB_OUTPUTS ${ORBITLAB_WEB_OUT}/vendor/${file})
endforeach()
add_custom_target(orbitlab_web ALL DEPENDS ${WEB_OUTPUTS})
