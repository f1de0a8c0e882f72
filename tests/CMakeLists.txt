# The engine test suite: one GoogleTest executable, every TEST registered with CTest.
add_executable(engine_tests
  engine_hard_cases_test.cpp
  engine_reference_test.cpp
  engine_invariants_test.cpp
  engine_forcing_test.cpp
  engine_forcing_bed_test.cpp
  engine_checkpoint_test.cpp
  engine_event_queue_test.cpp
  engine_observables_test.cpp
  scene_validation_test.cpp)
target_link_libraries(engine_tests PRIVATE wetsweep_app GTest::gtest GTest::gtest_main)
target_include_directories(engine_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The orchestrator's tests: arrest criterion and F_ex estimator.
add_executable(orchestrator_tests
  orchestrator_outcome_test.cpp
  orchestrator_estimator_test.cpp
  orchestrator_fits_test.cpp
  orchestrator_finite_size_test.cpp)
target_link_libraries(orchestrator_tests PRIVATE wetsweep_app GTest::gtest GTest::gtest_main)
target_include_directories(orchestrator_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The service's tests: study specs, the store, the daemon's scheduler (with a fake executor), the API.
add_executable(service_tests
  service_spec_test.cpp
  service_point_settings_test.cpp
  service_run_contract_test.cpp
  service_store_test.cpp
  service_csv_test.cpp
  service_archive_test.cpp
  service_slurm_executor_test.cpp
  service_daemon_test.cpp
  server_api_test.cpp
  report_finite_size_test.cpp)
target_link_libraries(service_tests PRIVATE wetsweep_app PkgConfig::HTTPLIB GTest::gtest GTest::gtest_main)
target_include_directories(service_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

include(GoogleTest)
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(orchestrator_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
gtest_discover_tests(service_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# End-to-end tests of the wetsweep command line.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:wetsweep>)
set_tests_properties(cli PROPERTIES TIMEOUT 300)

# The API against its OpenAPI document (server/openapi.json) on a real daemon: every route of
# server/routes.cpp is in the document, and every real answer, errors included, validates.
add_test(NAME openapi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openapi_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(openapi PROPERTIES TIMEOUT 300)

# The daemon end to end: kill -9 of the daemon and of a child, recovery, same F_ex.
add_test(NAME daemon COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/daemon_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(daemon PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# One estimator driver: `threshold` and a one-point study with the same seed make the same runs.
add_test(NAME threshold_study COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/threshold_study_test.sh $<TARGET_FILE:wetsweep>)
set_tests_properties(threshold_study PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# libFuzzer over the study-spec parser (clang++-14, ASan + UBSan), for a bounded time.
add_test(NAME fuzz_spec COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_spec_fuzz.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz_spec PROPERTIES TIMEOUT 300)

# The Slurm executor against a real single-node cluster (needs root, slurm-wlm and munge).
add_test(NAME slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(slurm PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# Load benchmark of the HTTP API (tests/api_load_bench.cpp): GET /api/studies/{id} from 4 client
# threads for 3 s, asserting no errors only (exit code); speed figures are recorded separately.
add_executable(api_load_bench api_load_bench.cpp)
target_link_libraries(api_load_bench PRIVATE wetsweep_server PkgConfig::HTTPLIB)
target_include_directories(api_load_bench PRIVATE ${CMAKE_SOURCE_DIR})
add_test(NAME api_load_bench COMMAND api_load_bench --seconds 3 --threads 4)
set_tests_properties(api_load_bench PROPERTIES LABELS bench TIMEOUT 60)

# The web dashboard in headless Chromium against a daemon with a small finished study.
add_test(NAME web_e2e COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web_e2e_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(web_e2e PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# `wetsweep report` on a finished smoke study: report.md, PNGs, CSVs; bad input refused.
add_test(NAME report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(report PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The daemon through the Slurm executor on a private single-node cluster: kill -9 and adoption
# of queued jobs (by id and by name), no resubmission, the local executor's F_ex, cancel.
add_test(NAME slurm_daemon COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_daemon_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(slurm_daemon PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)

# The web page's model (web/src/model.js) under node's built-in test runner: no browser, no npm.
add_test(NAME web_unit COMMAND node --test ${CMAKE_CURRENT_SOURCE_DIR}/web/model.test.mjs)
set_tests_properties(web_unit PROPERTIES TIMEOUT 60)
# Store archives end to end: export a finished smoke study, import it into empty stores (CLI and
# POST /api/import), the same report, fits and API answers; no run computed again; refusals.
add_test(NAME archive COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/archive_test.sh $<TARGET_FILE:wetsweep> ${CMAKE_SOURCE_DIR})
set_tests_properties(archive PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)

# The .deb: cpack, then the installed daemon (unpacked, or dpkg -i in CI) started as its
# systemd unit would, the smoke study through it, SIGTERM and resume, the man page.
add_test(NAME package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(package PROPERTIES TIMEOUT 400 RUN_SERIAL TRUE)
