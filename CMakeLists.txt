cmake_minimum_required(VERSION 3.18)
project(wetsweep VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-Wall -Wextra -Wpedantic)
# sqrt without errno lets the compiler inline it; results are unchanged (no -ffast-math: the
# engine relies on IEEE infinities and on results that do not depend on optimisation).
add_compile_options(-fno-math-errno -ffp-contract=off)

find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
# Store archives (orchestrator/store/archive.cpp): xz compression and a SHA-256 checksum.
pkg_check_modules(LZMA REQUIRED IMPORTED_TARGET liblzma)
pkg_check_modules(LIBCRYPTO REQUIRED IMPORTED_TARGET libcrypto)
find_package(Threads REQUIRED)

# The engine: no JSON, no logging, nothing heavy; everything else links it.
add_library(wetsweep_engine STATIC
  engine/checkpoint.cpp
  engine/engine.cpp
  engine/init.cpp
  engine/predict_pairs.cpp
  engine/scene.cpp)
target_include_directories(wetsweep_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The 4-lane AVX2 pair loops, chosen at run time (engine/predict_pairs.hpp): this one file is
# compiled with -mavx2 (no FMA, no contraction: every lane makes the scalar IEEE operations), so
# the rest of the engine still runs on any x86-64.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-mavx2 WETSWEEP_CXX_HAS_MAVX2)
if(WETSWEEP_CXX_HAS_MAVX2 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  add_library(wetsweep_engine_avx2 OBJECT engine/predict_avx2.cpp)
  target_include_directories(wetsweep_engine_avx2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(wetsweep_engine_avx2 PRIVATE -mavx2 -mno-fma -ffp-contract=off)
  target_sources(wetsweep_engine PRIVATE $<TARGET_OBJECTS:wetsweep_engine_avx2>)
  target_compile_definitions(wetsweep_engine PRIVATE WETSWEEP_HAVE_AVX2_UNIT)
endif()

# Measurement on top of the engine (orchestrator/measure): arrest criterion, F_ex estimator,
# collapse fits and their JSON. Eigen stays inside fits.cpp: no header of the project includes it.
add_library(wetsweep_measure STATIC
  orchestrator/measure/ceiling_watch.cpp
  orchestrator/measure/estimator.cpp
  orchestrator/measure/ey_star_criterion.cpp
  orchestrator/measure/fit_json.cpp
  orchestrator/measure/fits.cpp
  orchestrator/measure/horizons.cpp
  orchestrator/measure/outcome.cpp)
target_link_libraries(wetsweep_measure PUBLIC wetsweep_engine nlohmann_json::nlohmann_json PRIVATE Eigen3::Eigen)

# The service around them, one static library per folder of orchestrator/, each linking only
# the layers below it (orchestrator/README.md; tests/layers/check_includes.sh checks every
# include against the same order, since a static library alone does not stop one):
#   util < spec < store < run < executors < point < daemon, views (both on point)
# spec: study specs, scene files, a point's settings; store: the SQLite store (the schema is one
# SQL file, compiled in) and its archives; run: one run's contract and its key; executors: where
# runs execute; point: a point's life as data and one decision; daemon: the scheduler; views:
# what both the API and the command line print from stored rows.
add_library(wetsweep_util STATIC orchestrator/util/files.cpp)
target_include_directories(wetsweep_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

add_library(wetsweep_spec STATIC
  orchestrator/spec/point_json.cpp
  orchestrator/spec/scene_json.cpp
  orchestrator/spec/spec.cpp)
target_link_libraries(wetsweep_spec PUBLIC wetsweep_measure nlohmann_json::nlohmann_json)

file(READ ${CMAKE_CURRENT_SOURCE_DIR}/orchestrator/store/schema.sql WETSWEEP_SCHEMA_SQL)
configure_file(orchestrator/store/schema.sql.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/schema_sql.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS orchestrator/store/schema.sql)
add_library(wetsweep_store STATIC
  orchestrator/store/archive.cpp
  orchestrator/store/states.cpp
  orchestrator/store/store.cpp)
target_include_directories(wetsweep_store PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(wetsweep_store PUBLIC wetsweep_spec wetsweep_util spdlog::spdlog PkgConfig::SQLITE3
  Threads::Threads PRIVATE PkgConfig::LZMA PkgConfig::LIBCRYPTO)
target_compile_definitions(wetsweep_store PUBLIC WETSWEEP_VERSION="${PROJECT_VERSION}")

add_library(wetsweep_run STATIC
  orchestrator/run/result_json.cpp
  orchestrator/run/run_contract.cpp
  orchestrator/run/run_key.cpp)
target_link_libraries(wetsweep_run PUBLIC wetsweep_store)

add_library(wetsweep_executors STATIC
  orchestrator/executors/local_executor.cpp
  orchestrator/executors/slurm_executor.cpp)
target_link_libraries(wetsweep_executors PUBLIC wetsweep_run)

add_library(wetsweep_point STATIC
  orchestrator/point/point.cpp
  orchestrator/point/point_state.cpp
  orchestrator/point/study_prior.cpp)
target_link_libraries(wetsweep_point PUBLIC wetsweep_run)

add_library(wetsweep_daemon STATIC
  orchestrator/daemon/daemon.cpp
  orchestrator/daemon/retention.cpp)
target_link_libraries(wetsweep_daemon PUBLIC wetsweep_point wetsweep_executors)

add_library(wetsweep_views STATIC
  orchestrator/views/ceiling_view.cpp
  orchestrator/views/csv.cpp
  orchestrator/views/fit_points.cpp
  orchestrator/views/fit_view.cpp
  orchestrator/views/json_views.cpp
  orchestrator/views/measured_cf.cpp
  orchestrator/views/observation_time.cpp
  orchestrator/views/store_csv.cpp)
target_link_libraries(wetsweep_views PUBLIC wetsweep_point)

# Everything of orchestrator/, for the layers above (server, app) and the service tests.
add_library(wetsweep_service INTERFACE)
target_link_libraries(wetsweep_service INTERFACE wetsweep_daemon wetsweep_views)

# The HTTP/JSON API (cpp-httplib stays inside server/*.cpp). Debian's cpp-httplib is a compiled
# library (libcpp-httplib.so), not header-only: it is linked here.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(wetsweep_server STATIC
  server/api.cpp
  server/metrics.cpp
  server/routes.cpp
  server/static_files.cpp)
target_link_libraries(wetsweep_server PUBLIC wetsweep_service PRIVATE PkgConfig::HTTPLIB)
# The OpenAPI document of the routes, compiled in (served at GET /api/openapi.json).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/server/openapi.json WETSWEEP_OPENAPI_JSON)
configure_file(server/openapi.json.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/openapi_json.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS server/openapi.json)
target_include_directories(wetsweep_server PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# Command-line layer: scene files, result files, subcommands.
add_library(wetsweep_app STATIC
  app/bench_command.cpp
  app/client_commands.cpp
  app/gc_command.cpp
  app/judge_command.cpp
  app/run_command.cpp
  app/serve_command.cpp
  app/threshold_command.cpp
  app/usage.cpp
  app/report/report_command.cpp
  app/report/report_csv.cpp
  app/report/report_files.cpp
  app/report/report_format.cpp
  app/report/report_markdown.cpp
  app/report/report_model.cpp
  app/report/report_plots.cpp
  app/report/report_views.cpp)
target_link_libraries(wetsweep_app PUBLIC wetsweep_server
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(wetsweep_app PRIVATE WETSWEEP_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web/dist")
# An installed binary serves the installed page: its place relative to the binary's (bin/ ->
# share/wetsweep/web), so that it is found under any prefix and in an unpacked .deb.
include(GNUInstallDirs)
file(RELATIVE_PATH WETSWEEP_WEB_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/wetsweep/web)
target_compile_definitions(wetsweep_app PRIVATE WETSWEEP_WEB_DIR_FROM_BIN="${WETSWEEP_WEB_FROM_BIN}")

add_executable(wetsweep app/main.cpp)
target_link_libraries(wetsweep PRIVATE wetsweep_app)

# cmake --install and the .deb (cpack): packaging/package.cmake.
include(packaging/package.cmake)

enable_testing()
add_subdirectory(tests)
