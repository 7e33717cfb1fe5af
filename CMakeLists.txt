# morpho: design-optimisation engine for fluidic soft-actuator networks.
#
# Targets: morpho_shared and morpho_static (libmorpho.so / libmorpho.a, the
# library; only the MO_API functions of include/morpho/ are exported from the
# shared one), morpho (the command-line tool, on the static library), the
# tests, and the Python package (src/python) staged into build/python.
cmake_minimum_required(VERSION 3.25)

# The version is written once, in include/morpho/version.h.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/morpho/version.h _mv REGEX "#define MORPHO_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(part MAJOR MINOR PATCH)
  string(REGEX MATCH "MORPHO_VERSION_${part} ([0-9]+)" _m "${_mv}")
  set(MORPHO_VERSION_${part} ${CMAKE_MATCH_1})
endforeach()
project(morpho VERSION ${MORPHO_VERSION_MAJOR}.${MORPHO_VERSION_MINOR}.${MORPHO_VERSION_PATCH} LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(MORPHO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MORPHO_TSAN "Build with ThreadSanitizer" OFF)
option(MORPHO_WERROR "Treat warnings as errors" OFF)
option(MORPHO_BUILD_TESTS "Build the tests" ON)
option(MORPHO_PYTHON "Stage and test the Python package" ON)
# MPI (design/mpi.c): `mpirun -n K morpho sweep|optimize` spreads one search
# over K ranks; on by default when an MPI library is found.
find_package(MPI COMPONENTS C QUIET)
option(MORPHO_MPI "Distribute sweeps and searches over MPI ranks" ${MPI_C_FOUND})
option(MORPHO_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; with ASan and UBSan)" OFF)
option(MORPHO_TOOL_STATIC_DEPS "Link the tool with the dependencies' static archives where they exist" ON)

add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wfloat-conversion)
if(MORPHO_WERROR)
  add_compile_options(-Werror)
endif()
if(MORPHO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MORPHO_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MORPHO_FUZZ needs clang (-DCMAKE_C_COMPILER=clang)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MORPHO_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# ---- dependencies (Debian packages, see bootstrap) ---------------------------
find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
find_package(Threads REQUIRED)

# SUNDIALS: Debian's SUNDIALSConfig.cmake drags in MPI/PETSc targets, so the
# few serial libraries morpho needs are located directly.
set(MORPHO_SUNDIALS_LIBS cvodes arkode ida kinsol nvecserial sunmatrixdense sunmatrixband sunmatrixsparse
    sunlinsoldense sunlinsolband sunlinsolklu sunlinsolspgmr sunnonlinsolnewton)
set(SUNDIALS_LIBRARIES "")
foreach(lib IN LISTS MORPHO_SUNDIALS_LIBS)
  find_library(SUNDIALS_${lib}_LIB NAMES sundials_${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBRARIES ${SUNDIALS_${lib}_LIB})
endforeach()
find_path(SUNDIALS_INCLUDE_DIR sundials/sundials_version.h REQUIRED)
# KLU (SuiteSparse; Debian's libsuitesparse-dev, headers in suitesparse/),
# behind SUNDIALS' sunlinsolklu, with the orderings and the utilities it calls.
set(MORPHO_KLU_LIBS klu amd colamd btf suitesparseconfig)
foreach(lib IN LISTS MORPHO_KLU_LIBS)
  find_library(KLU_${lib}_LIB NAMES ${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBRARIES ${KLU_${lib}_LIB})
endforeach()
file(STRINGS ${SUNDIALS_INCLUDE_DIR}/sundials/sundials_config.h _sv REGEX "#define SUNDIALS_VERSION_MAJOR")
string(REGEX MATCH "[0-9]+" SUNDIALS_VERSION_MAJOR "${_sv}")
if(NOT SUNDIALS_VERSION_MAJOR EQUAL 6)
  message(FATAL_ERROR "morpho needs SUNDIALS 6.x, found major version ${SUNDIALS_VERSION_MAJOR}")
endif()
# sunlinsol_klu.h includes klu.h: SuiteSparse's headers go with SUNDIALS' everywhere
find_path(KLU_INCLUDE_DIR klu.h PATH_SUFFIXES suitesparse REQUIRED)
set(SUNDIALS_INCLUDE_DIR ${SUNDIALS_INCLUDE_DIR} ${KLU_INCLUDE_DIR})

if(MORPHO_MPI)
  find_package(MPI COMPONENTS C REQUIRED)
  message(STATUS "MPI: ${MPI_C_LIBRARIES} (MORPHO_MPI on)")
endif()

# Every library the static library needs, as files, for its users and morpho.pc.
# MPI is not among them: only the MPI module (below) links it.
set(MORPHO_DEP_LIBS ${GSL_LINK_LIBRARIES} ${JANSSON_LINK_LIBRARIES} ${NLOPT_LINK_LIBRARIES} ${SUNDIALS_LIBRARIES}
  ${CMAKE_DL_LIBS})

# ---- the library --------------------------------------------------------------
file(GLOB_RECURSE MORPHO_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.c)
list(FILTER MORPHO_LIB_SOURCES EXCLUDE REGEX "/src/cli/")
list(FILTER MORPHO_LIB_SOURCES EXCLUDE REGEX "/src/design/mpi_shim\\.c$") # the MPI module's own
if(NOT MORPHO_MPI)
  list(FILTER MORPHO_LIB_SOURCES EXCLUDE REGEX "/src/design/mpi\\.c$")
endif()
file(GLOB_RECURSE MORPHO_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.c)

# One set of position-independent objects with hidden symbols for both libraries.
add_library(morpho_objects OBJECT ${MORPHO_LIB_SOURCES})
set_target_properties(morpho_objects PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
target_include_directories(morpho_objects
  PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_SOURCE_DIR}/src ${SUNDIALS_INCLUDE_DIR})
target_compile_definitions(morpho_objects PRIVATE _XOPEN_SOURCE=700
  MORPHO_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/morpho" MORPHO_INSTALL_LIBDIR="${CMAKE_INSTALL_FULL_LIBDIR}")
target_link_libraries(morpho_objects PRIVATE PkgConfig::GSL PkgConfig::JANSSON PkgConfig::NLOPT)
if(MORPHO_MPI)
  target_compile_definitions(morpho_objects PRIVATE MORPHO_MPI)
  # The MPI module, lib/morpho/morpho-mpi.so (design/mpi_api.h): the only
  # code linked against MPI, opened by design/mpi.c under mpirun only.
  add_library(morpho_mpi MODULE ${CMAKE_SOURCE_DIR}/src/design/mpi_shim.c)
  set_target_properties(morpho_mpi PROPERTIES OUTPUT_NAME morpho-mpi PREFIX "" SUFFIX ".so"
    C_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/morpho)
  target_include_directories(morpho_mpi PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(morpho_mpi PRIVATE MPI::MPI_C)
  install(TARGETS morpho_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/morpho)
endif()
# The steppers' vector operations must round as SUNDIALS' serial vector does
# (src/engine/steppers/nvector.c): never contract a*x + y into one FMA rounding
# (ISO C mode has contraction off already; this keeps it off with -march flags
# that have FMA), and vectorise their loops at -O2 too (GCC 12's default cost
# model there leaves loops of unknown length scalar; element-wise SSE2 rounds
# each element as scalar code does, and reductions are never reassociated
# without -ffast-math).
set(MORPHO_NVECTOR_FLAGS -ffp-contract=off)
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  list(APPEND MORPHO_NVECTOR_FLAGS -ftree-vectorize -fvect-cost-model=dynamic)
endif()
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/engine/steppers/nvector.c PROPERTIES
  COMPILE_OPTIONS "${MORPHO_NVECTOR_FLAGS}")

add_library(morpho_shared SHARED $<TARGET_OBJECTS:morpho_objects>)
set_target_properties(morpho_shared PROPERTIES OUTPUT_NAME morpho VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR} EXPORT_NAME morpho)
target_link_libraries(morpho_shared PRIVATE ${MORPHO_DEP_LIBS} Threads::Threads m)
target_include_directories(morpho_shared PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

add_library(morpho_static STATIC $<TARGET_OBJECTS:morpho_objects>)
set_target_properties(morpho_static PROPERTIES OUTPUT_NAME morpho EXPORT_NAME morpho_static)
target_include_directories(morpho_static PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(morpho_static INTERFACE Threads::Threads m)
foreach(lib IN LISTS MORPHO_DEP_LIBS)
  target_link_libraries(morpho_static INTERFACE ${lib})
endforeach()
add_library(morpho::morpho ALIAS morpho_shared)
add_library(morpho::morpho_static ALIAS morpho_static)

# The tool and the tests also use the internal headers beside the sources.
add_library(morpho_internal INTERFACE)
target_include_directories(morpho_internal INTERFACE ${CMAKE_SOURCE_DIR}/src ${SUNDIALS_INCLUDE_DIR})
target_compile_definitions(morpho_internal INTERFACE _XOPEN_SOURCE=700)
target_link_libraries(morpho_internal INTERFACE morpho_static PkgConfig::GSL PkgConfig::JANSSON PkgConfig::NLOPT)

# The shipped data, staged beside the build's binaries as an install has it
# beside bin/ and lib/ (base/datadir.h).
file(GLOB MORPHO_CURVES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/problems/actuators/*.csv)
foreach(curve IN LISTS MORPHO_CURVES)
  get_filename_component(name ${curve} NAME)
  configure_file(${curve} ${CMAKE_BINARY_DIR}/share/morpho/actuators/${name} COPYONLY)
endforeach()

# ---- the command-line tool -------------------------------------------------------
# The tool links the dependencies' static archives where the system has them
# (Debian's libsundials-dev, libgsl-dev and libjansson-dev ship them; NLopt
# stays shared): the dynamic loader mapping and relocating ten shared
# libraries was the larger part of the tool's start-up, a floor under every
# command (`morpho bench process`).  Each library without an archive beside
# it is linked as it is; the library and the tests are not affected.
add_executable(morpho ${MORPHO_CLI_SOURCES})
if(MORPHO_MPI)
  add_dependencies(morpho morpho_mpi) # `mpirun morpho` needs the module built beside it
endif()
set(MORPHO_TOOL_DEP_LIBS "")
foreach(lib IN LISTS MORPHO_DEP_LIBS)
  string(REGEX REPLACE "\\.so$" ".a" archive "${lib}")
  get_filename_component(name "${lib}" NAME)
  if(MORPHO_TOOL_STATIC_DEPS AND NOT MORPHO_SANITIZE AND NOT MORPHO_TSAN AND NOT MORPHO_FUZZ AND EXISTS "${archive}"
     AND NOT name MATCHES "^lib(c|m|dl|rt|pthread)\\.so$") # the C library's own stay shared
    list(APPEND MORPHO_TOOL_DEP_LIBS "${archive}")
  else()
    list(APPEND MORPHO_TOOL_DEP_LIBS "${lib}")
  endif()
endforeach()
if(MORPHO_TOOL_DEP_LIBS STREQUAL MORPHO_DEP_LIBS)
  target_link_libraries(morpho PRIVATE morpho_internal)
else()
  # the internal headers and the dependencies' headers, without their shared libraries
  target_include_directories(morpho PRIVATE ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/src ${SUNDIALS_INCLUDE_DIR}
    ${GSL_INCLUDE_DIRS} ${JANSSON_INCLUDE_DIRS} ${NLOPT_INCLUDE_DIRS})
  target_compile_definitions(morpho PRIVATE _XOPEN_SOURCE=700)
  add_dependencies(morpho morpho_static)
  target_link_libraries(morpho PRIVATE $<TARGET_FILE:morpho_static>
    "-Wl,--start-group" ${MORPHO_TOOL_DEP_LIBS} "-Wl,--end-group" Threads::Threads m)
endif()

# ---- install: libraries, headers, tool, data, pkg-config, CMake package ------------
install(TARGETS morpho_shared morpho_static EXPORT morphoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS morpho RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/morpho DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES ${MORPHO_CURVES} DESTINATION ${CMAKE_INSTALL_DATADIR}/morpho/actuators)
install(EXPORT morphoTargets NAMESPACE morpho:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/morpho)
configure_package_config_file(${CMAKE_SOURCE_DIR}/src/package/morphoConfig.cmake.in
  ${CMAKE_BINARY_DIR}/morphoConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/morpho)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/morphoConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/morphoConfig.cmake ${CMAKE_BINARY_DIR}/morphoConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/morpho)
set(MORPHO_PC_LIBS_PRIVATE "")
foreach(lib IN LISTS SUNDIALS_LIBRARIES)
  string(APPEND MORPHO_PC_LIBS_PRIVATE " ${lib}")
endforeach()
foreach(lib IN LISTS CMAKE_DL_LIBS)
  string(APPEND MORPHO_PC_LIBS_PRIVATE " -l${lib}")
endforeach()
# relocatable: the prefix is found from the .pc file's own place
file(RELATIVE_PATH MORPHO_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${CMAKE_SOURCE_DIR}/src/package/morpho.pc.in ${CMAKE_BINARY_DIR}/morpho.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/morpho.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# ---- Python ---------------------------------------------------------------------
if(MORPHO_PYTHON)
  # Debian's interpreter, which has python3-numpy (bootstrap), before others on PATH
  if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE _np OUTPUT_QUIET ERROR_QUIET)
  if(NOT _np EQUAL 0)
    message(WARNING "${Python3_EXECUTABLE} has no numpy (Debian package python3-numpy): the Python tests will fail")
  endif()
  add_subdirectory(src/python)
endif()

if(MORPHO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MORPHO_FUZZ AND NOT MORPHO_BUILD_TESTS)
  add_subdirectory(tests/fuzz)
endif()
