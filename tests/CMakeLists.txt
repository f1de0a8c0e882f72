# One GoogleTest program per layer, each linking only its own layer (and, through it, the layers
# below): a test, or a header it includes, that reaches up a layer fails to link.
# tests/README.md says what each folder holds.

# engine/: the pair rules, the event loop, forcing, checkpoints, the event queue.
add_executable(engine_tests
  engine/engine_checkpoint_test.cpp
  engine/engine_event_queue_test.cpp
  engine/engine_flow_frame_test.cpp
  engine/engine_forcing_bed_test.cpp
  engine/engine_forcing_test.cpp
  engine/engine_hard_cases_test.cpp
  engine/engine_invariants_test.cpp
  engine/engine_observables_test.cpp
  engine/engine_reference_test.cpp
  engine/engine_simd_paths_test.cpp
  engine/engine_start_height_test.cpp)
target_link_libraries(engine_tests PRIVATE wetsweep_engine GTest::gtest GTest::gtest_main)
target_include_directories(engine_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The engine's trajectories bit for bit as engine 2 of main (digests of fixed runs; speed changes
# must keep them): tests/engine/trajectory_identity.sh.
add_test(NAME engine_trajectory_identity
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/engine/trajectory_identity.sh $<TARGET_FILE:wetsweep>)
set_tests_properties(engine_trajectory_identity PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
# The bench's spun-up scenes: the cache of checkpoints is read, refused when damaged, and made
# again with the same result (tests/engine/bench_cache.sh; about 25 s).
add_test(NAME engine_bench_cache COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/engine/bench_cache.sh $<TARGET_FILE:wetsweep>)
set_tests_properties(engine_bench_cache PROPERTIES TIMEOUT 180)
# The AVX2 unit (engine/predict_avx2.cpp) defines one external symbol: no inline
# function compiled there with AVX instructions can reach the rest of the engine.
if(TARGET wetsweep_engine_avx2)
  add_test(NAME engine_avx2_unit
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/engine/avx2_unit_symbols.sh "$<TARGET_OBJECTS:wetsweep_engine_avx2>")
endif()

# measure/: the arrest criterion, the F_ex estimator, the collapse fits.
add_executable(measure_tests
  measure/orchestrator_estimator_test.cpp
  measure/orchestrator_finite_size_test.cpp
  measure/orchestrator_fits_test.cpp
  measure/orchestrator_horizons_test.cpp
  measure/orchestrator_outcome_test.cpp)
target_link_libraries(measure_tests PRIVATE wetsweep_measure GTest::gtest GTest::gtest_main)
target_include_directories(measure_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# service/: scene files, specs, point settings, the run contract, the store and its archives,
# CSV, the Slurm executor, the daemon's scheduler with a fake executor.
add_executable(service_tests
  service/scene_validation_test.cpp
  service/service_ceiling_view_test.cpp
  service/service_archive_test.cpp
  service/service_csv_test.cpp
  service/service_local_executor_test.cpp
  service/service_daemon_test.cpp
  service/service_point_settings_test.cpp
  service/service_point_test.cpp
  service/service_retention_test.cpp
  service/service_run_contract_test.cpp
  service/service_slurm_executor_test.cpp
  service/service_spec_test.cpp
  service/service_store_test.cpp)
target_link_libraries(service_tests PRIVATE wetsweep_service GTest::gtest GTest::gtest_main)
target_include_directories(service_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# tests/fuzz/archive_regressions and the committed archives are read from the source tree.
target_compile_definitions(service_tests PRIVATE WETSWEEP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# server/: the HTTP API on a real server. It links the command-line layer for one test only:
# the API's fit over several studies must be the report's (app/report), the same rule.
add_executable(server_tests
  server/server_api_test.cpp)
target_link_libraries(server_tests PRIVATE wetsweep_app PkgConfig::HTTPLIB GTest::gtest GTest::gtest_main)
target_include_directories(server_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(server_tests PRIVATE WETSWEEP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# app/: the command-line layer: the report's model and views on synthetic stores.
add_executable(app_tests
  app/report_ceiling_test.cpp
  app/report_finite_size_test.cpp)
target_link_libraries(app_tests PRIVATE wetsweep_app GTest::gtest GTest::gtest_main)
target_include_directories(app_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The layers: no include reaches up a layer (orchestrator/README.md), and the check can fail.
add_test(NAME layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_includes.sh ${CMAKE_SOURCE_DIR} --self-test)
# States are types: no string comparison of a state outside orchestrator/store/states.cpp.
add_test(NAME state_strings COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_state_strings.sh ${CMAKE_SOURCE_DIR} --self-test)

include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(measure_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(service_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(app_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# End-to-end tests of the wetsweep command line.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_test.sh $<TARGET_FILE:wetsweep>)
# Every study spec shipped in studies/ is accepted by `wetsweep submit` (tests/e2e/shipped_specs_test.sh).
add_test(NAME shipped_specs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/shipped_specs_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(shipped_specs PROPERTIES TIMEOUT 120)
set_tests_properties(cli PROPERTIES TIMEOUT 300)

# The API against its OpenAPI document (server/openapi.json) on a real daemon: every route of
# server/routes.cpp is in the document, and every real answer, errors included, validates.
add_test(NAME openapi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/server/openapi_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(openapi PROPERTIES TIMEOUT 300)

# The daemon end to end: kill -9 of the daemon and of a child, recovery, same F_ex.
add_test(NAME daemon COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/daemon_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(daemon PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
# Continuations of undecided runs on a real daemon and engine, with kill -9 during them.
add_test(NAME continuation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/continuation_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(continuation PROPERTIES TIMEOUT 900)

# One estimator driver: `threshold` and a one-point study with the same seed make the same runs.
add_test(NAME threshold_study COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/threshold_study_test.sh $<TARGET_FILE:wetsweep>)
set_tests_properties(threshold_study PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# libFuzzer over the study-spec parser (clang++-14, ASan + UBSan), for a bounded time.
add_test(NAME fuzz_spec COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_spec_fuzz.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz_spec PROPERTIES TIMEOUT 300)
# libFuzzer over the archive reader and import, 60 s, seeded by the committed archives and the
# hand-made ones of issue 29 (tests/fuzz/archive_regressions).
add_test(NAME fuzz_archive COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_archive_fuzz.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz-archive 60)
set_tests_properties(fuzz_archive PROPERTIES TIMEOUT 600)

# The Slurm executor against a real single-node cluster (needs root, slurm-wlm and munge).
add_test(NAME slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/slurm_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(slurm PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# Load benchmark of the HTTP API (tests/server/api_load_bench.cpp): GET /api/studies/{id} from 4 client
# threads for 3 s, asserting no errors only (exit code); speed figures are recorded separately.
add_executable(api_load_bench server/api_load_bench.cpp)
target_link_libraries(api_load_bench PRIVATE wetsweep_server PkgConfig::HTTPLIB)
target_include_directories(api_load_bench PRIVATE ${CMAKE_SOURCE_DIR})
add_test(NAME api_load_bench COMMAND api_load_bench --seconds 3 --threads 4)
set_tests_properties(api_load_bench PROPERTIES LABELS bench TIMEOUT 60)

# The web dashboard in headless Chromium against a daemon with a small finished study.
add_test(NAME web_e2e COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/web_e2e_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(web_e2e PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# `wetsweep report` on a finished smoke study: report.md, PNGs, CSVs; bad input refused.
add_test(NAME report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/report_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(report PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The daemon through the Slurm executor on a private single-node cluster: kill -9 and adoption
# of queued jobs (by id and by name), no resubmission, the local executor's F_ex, cancel.
add_test(NAME slurm_daemon COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/slurm_daemon_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(slurm_daemon PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# The web page's model (web/src/model.js) under node's built-in test runner: no browser, no npm.
add_test(NAME web_unit COMMAND node --test ${CMAKE_CURRENT_SOURCE_DIR}/web/model.test.mjs ${CMAKE_CURRENT_SOURCE_DIR}/web/route.test.mjs)
set_tests_properties(web_unit PROPERTIES TIMEOUT 60)
# Store archives end to end: export a finished smoke study, import it into empty stores (CLI and
# POST /api/import), the same report, fits and API answers; no run computed again; refusals.
add_test(NAME archive COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/archive_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(archive PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
# Issue 29: hand-made archives refused by the CLI and the API naming their field, the store intact
# and the daemon up; a store holding deep values read without a crash; Content-Length framing.
add_test(NAME archive_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/archive_input_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(archive_input PROPERTIES TIMEOUT 300)
# The committed results reproduce: each archive of studies/results/archives/manifest.tsv imported
# into an empty store gives its committed report and the same fit over the API.
add_test(NAME committed_results COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/committed_results_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(committed_results PROPERTIES TIMEOUT 300)
# The committed reports' naive and master fits (fits.json, and report.md's master fit at the
# largest L, each box alone) computed again from their points.csv by an independent weighted
# least squares in plain Python.
add_test(NAME committed_fits_independent COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e/committed_fits_check.py ${CMAKE_SOURCE_DIR})
set_tests_properties(committed_fits_independent PROPERTIES TIMEOUT 60)

# The .deb: cpack, then the installed daemon (unpacked, or dpkg -i in CI) started as its
# systemd unit would, the smoke study through it, SIGTERM and resume, the man page.
add_test(NAME package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/package_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(package PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)

# Benchmark of the scheduler (tests/service/scheduler_bench.cpp): 10,000 queued points, 2 busy
# workers (fake jobs of 2 s), the scheduler's CPU, the paginated list's latency, a new study's
# first start. Not a test (no ctest entry): its figures are recorded in docs/speed.md.
# What the study width prior does to a store's real points (tests/service/width_prior_replay.cpp;
# figures in orchestrator/measure/README.md). Not a test either.
add_executable(width_prior_replay service/width_prior_replay.cpp)
target_link_libraries(width_prior_replay PRIVATE wetsweep_service)
target_include_directories(width_prior_replay PRIVATE ${CMAKE_SOURCE_DIR})

# What the floor of the width prior (w_rel_min) does to coverage, runs and half-widths, on
# synthetic steps and on studies/coverage's real points (tests/measure/width_floor_bench.cpp;
# figures in studies/coverage/README.md). Not a test either.
add_executable(width_floor_bench measure/width_floor_bench.cpp)
target_link_libraries(width_floor_bench PRIVATE wetsweep_measure)
target_include_directories(width_floor_bench PRIVATE ${CMAKE_SOURCE_DIR})

add_executable(scheduler_bench service/scheduler_bench.cpp)
target_link_libraries(scheduler_bench PRIVATE wetsweep_server PkgConfig::HTTPLIB)
target_include_directories(scheduler_bench PRIVATE ${CMAKE_SOURCE_DIR})
