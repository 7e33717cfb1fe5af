# The Python package (ctypes over libmorpho.so): staged into build/python/
# with a _config.py naming the built library, and installed into
# <libdir>/python3/dist-packages/ with one naming the installed library.
file(GLOB MORPHO_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/morpho/*.py)
foreach(f IN LISTS MORPHO_PY_SOURCES)
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${CMAKE_BINARY_DIR}/python/morpho/${name} COPYONLY)
endforeach()
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/python/morpho/_config.py
  CONTENT "# Written by the build: the library this package loads.\nLIBRARY = '$<TARGET_FILE:morpho_shared>'\n")

set(MORPHO_PY_DEST ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/morpho)
install(FILES ${MORPHO_PY_SOURCES} DESTINATION ${MORPHO_PY_DEST})
# the prefix is known only at install time (cmake --install --prefix P)
install(CODE "file(WRITE \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${MORPHO_PY_DEST}/_config.py\"
  \"# Written by cmake --install: the library this package loads.\\nLIBRARY = '\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/$<TARGET_FILE_NAME:morpho_shared>'\\n\")")
# the example's scene beside it: an install has no problems/ folder (its curve, NM-low, is in share/morpho/actuators)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/examples/sweep_bore.py ${CMAKE_SOURCE_DIR}/problems/fig3-config4.json
  DESTINATION ${CMAKE_INSTALL_DATADIR}/morpho/examples)
