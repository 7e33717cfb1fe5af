# morpho: design-optimisation engine for fluidic soft-actuator networks.
cmake_minimum_required(VERSION 3.25)
project(morpho VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MORPHO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MORPHO_WERROR "Treat warnings as errors" OFF)

add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes)
if(MORPHO_WERROR)
  add_compile_options(-Werror)
endif()
if(MORPHO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
find_package(Threads REQUIRED)

# SUNDIALS: Debian's SUNDIALSConfig.cmake drags in MPI/PETSc targets, so the
# few serial libraries morpho needs are located directly.
set(MORPHO_SUNDIALS_LIBS cvodes arkode ida nvecserial sunmatrixdense sunmatrixband
    sunlinsoldense sunlinsolband sunnonlinsolnewton)
set(SUNDIALS_LIBRARIES "")
foreach(lib IN LISTS MORPHO_SUNDIALS_LIBS)
  find_library(SUNDIALS_${lib}_LIB NAMES sundials_${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBRARIES ${SUNDIALS_${lib}_LIB})
endforeach()
find_path(SUNDIALS_INCLUDE_DIR sundials/sundials_version.h REQUIRED)
file(STRINGS ${SUNDIALS_INCLUDE_DIR}/sundials/sundials_config.h _sv REGEX "#define SUNDIALS_VERSION_MAJOR")
string(REGEX MATCH "[0-9]+" SUNDIALS_VERSION_MAJOR "${_sv}")
if(NOT SUNDIALS_VERSION_MAJOR EQUAL 6)
  message(FATAL_ERROR "morpho needs SUNDIALS 6.x, found major version ${SUNDIALS_VERSION_MAJOR}")
endif()

file(GLOB_RECURSE MORPHO_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.c)
list(FILTER MORPHO_LIB_SOURCES EXCLUDE REGEX "/src/cli/")
file(GLOB_RECURSE MORPHO_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.c)
add_library(morpho_lib STATIC ${MORPHO_LIB_SOURCES})
set_target_properties(morpho_lib PROPERTIES OUTPUT_NAME morpho)
target_include_directories(morpho_lib PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/src ${SUNDIALS_INCLUDE_DIR})
target_compile_definitions(morpho_lib PUBLIC
  MORPHO_VERSION="${PROJECT_VERSION}"
  MORPHO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  _XOPEN_SOURCE=700)
target_link_libraries(morpho_lib PUBLIC PkgConfig::GSL PkgConfig::JANSSON PkgConfig::NLOPT
  ${SUNDIALS_LIBRARIES} Threads::Threads m)

add_executable(morpho ${MORPHO_CLI_SOURCES})
target_link_libraries(morpho PRIVATE morpho_lib)

enable_testing()
add_subdirectory(tests)
