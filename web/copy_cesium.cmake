# Copies CesiumJS's built library (Cesium.js and the Assets, Workers, ThirdParty and Widgets it
# loads at run time, the Natural Earth II imagery among the Assets) into the dashboard's
# vendor/cesium, and stores a gzipped copy of each text file beside it, as for the other files.
# Run by web/CMakeLists.txt with -DSOURCE=... -DDESTINATION=... -DGZIP=... -DSTAMP=...
file(REMOVE_RECURSE ${DESTINATION})
file(MAKE_DIRECTORY ${DESTINATION})
file(COPY ${SOURCE}/Cesium.js ${SOURCE}/Assets ${SOURCE}/Workers ${SOURCE}/ThirdParty ${SOURCE}/Widgets
     DESTINATION ${DESTINATION})
file(GLOB_RECURSE texts ${DESTINATION}/*.js ${DESTINATION}/*.json ${DESTINATION}/*.css ${DESTINATION}/*.xml)
foreach(text IN LISTS texts)
  execute_process(COMMAND ${GZIP} -9 -n -k -f ${text} RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR "gzip ${text} failed")
  endif()
endforeach()
file(TOUCH ${STAMP})
