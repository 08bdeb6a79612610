# Process-level tests: real executables started as child processes.
# The whole-system real-time tests (label dds) are not run under ThreadSanitizer (deploy/test.sh
# runs -L "unit|process" there), so the Tsan build does not build them.
if(CMAKE_BUILD_TYPE STREQUAL "Tsan")
  set(QUAD_BUILD_DDS_TESTS OFF)
else()
  set(QUAD_BUILD_DDS_TESTS ON)
endif()
quad_add_gtest(experiment_cli_test SRC experiment_cli_test.cc LABELS process)
target_compile_definitions(experiment_cli_test PRIVATE
  QUAD_EXPERIMENT_BIN="$<TARGET_FILE:sdre_experiment>" QUAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(experiment_cli_test sdre_experiment)
quad_add_gtest(process_util_test SRC process_util_test.cc LABELS process)
quad_add_gtest(plant_cli_test SRC plant_cli_test.cc
               LIBS quad_service_dds quad_sim quad_control LABELS process)
target_compile_definitions(plant_cli_test PRIVATE QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>")
add_dependencies(plant_cli_test quad_plant)

# The whole system over real Fast DDS (label dds). RUN_SERIAL: the real-time tests measure a
# 1 kHz loop and must not share the two cores with the rest of the suite.
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(system_test SRC system_test.cc
               LIBS quad_sim quad_control quad_config LABELS dds RUN_SERIAL)
target_compile_definitions(system_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_RUNLOG_BIN="$<TARGET_FILE:quad_runlog_cli>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(system_test quad_plant quad_controller quadctl quad_monitor quad_runlog_cli)
endif()
quad_add_gtest(monitor_cli_test SRC monitor_cli_test.cc LIBS quad_runlog LABELS process)
target_compile_definitions(monitor_cli_test PRIVATE QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
                                                    QUAD_RUNLOG_BIN="$<TARGET_FILE:quad_runlog_cli>")
add_dependencies(monitor_cli_test quad_monitor quad_runlog_cli)
quad_add_gtest(controller_cli_test SRC controller_cli_test.cc
               LIBS quad_service_dds quad_model LABELS process)
target_compile_definitions(controller_cli_test PRIVATE
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>" QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>")
add_dependencies(controller_cli_test quad_controller quadctl)
# Foreign states with seq anomalies, a swap request flood, and everything of a hostile
# participant at once, against the flying system (label dds, serial: real time).
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(input_anomaly_test SRC input_anomaly_test.cc
               LIBS quad_service_dds quad_model LABELS dds RUN_SERIAL)
target_compile_definitions(input_anomaly_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_HOSTILE_BIN="$<TARGET_FILE:quad_hostile>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(input_anomaly_test quad_plant quad_controller quad_monitor quad_hostile)
endif()
quad_add_gtest(bad_files_test SRC bad_files_test.cc LABELS process)
target_compile_definitions(bad_files_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_RUNLOG_BIN="$<TARGET_FILE:quad_runlog_cli>")
add_dependencies(bad_files_test quad_plant quad_controller quadctl quad_monitor quad_runlog_cli)
quad_add_gtest(monitor_bounds_test SRC monitor_bounds_test.cc LIBS quad_service_dds quad_runlog
               LABELS process)
target_compile_definitions(monitor_bounds_test PRIVATE
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>" QUAD_RUNLOG_BIN="$<TARGET_FILE:quad_runlog_cli>")
add_dependencies(monitor_bounds_test quad_monitor quad_runlog_cli)

# Malformed samples from tests/tools/quad_hostile on every topic while the services run
# (domains 120-124).
quad_add_gtest(hostile_input_test SRC hostile_input_test.cc LABELS process)
target_compile_definitions(hostile_input_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_HOSTILE_BIN="$<TARGET_FILE:quad_hostile>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(hostile_input_test quad_plant quad_controller quadctl quad_monitor quad_hostile)

# A build of another IDL contract (tests/tools/quad_skew_publisher) is refused and reported
# (domains 125-126).
quad_add_gtest(contract_skew_test SRC contract_skew_test.cc LABELS process)
target_compile_definitions(contract_skew_test PRIVATE
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_SKEW_BIN="$<TARGET_FILE:quad_skew_publisher>"
  QUAD_IDL_CONTRACT_HASH="${QUAD_IDL_CONTRACT_HASH}"
  QUAD_SKEW_CONTRACT_HASH="${QUAD_SKEW_CONTRACT_HASH}"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(contract_skew_test quad_controller quad_monitor quad_skew_publisher)

# Another vendor reads the topics: a Cyclone DDS reader built from idl/ by Cyclone's idlc
# (tests/tools/cyclone) during a flight without DDS-Security (domain 109).
quad_add_gtest(vendor_interop_test SRC vendor_interop_test.cc LABELS process)
target_compile_definitions(vendor_interop_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_CYCLONE_READER_BIN="$<TARGET_FILE:quad_cyclone_reader>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(vendor_interop_test quad_plant quad_controller quadctl quad_cyclone_reader)

# Injected latency, jitter and loss over real processes (domains 160-169; serial: real time).
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(injection_test SRC injection_test.cc LABELS dds RUN_SERIAL)
target_compile_definitions(injection_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(injection_test quad_plant quad_controller quad_monitor)
endif()

# Late controls applied in real time over a delayed link (domains 190-191; serial: real time).
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(late_control_test SRC late_control_test.cc LABELS dds RUN_SERIAL)
target_compile_definitions(late_control_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(late_control_test quad_plant quad_controller)
endif()

# The latency lab's real-time run library over real processes (domains 194-195; serial).
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(realtime_run_test SRC realtime_run_test.cc LIBS quad_lab_realtime
               LABELS dds RUN_SERIAL)
target_compile_definitions(realtime_run_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(realtime_run_test quad_plant quad_controller)
endif()

quad_add_gtest(delay_margin_cli_test SRC delay_margin_cli_test.cc LABELS process)
target_compile_definitions(delay_margin_cli_test PRIVATE
  QUAD_DELAY_MARGIN_BIN="$<TARGET_FILE:sdre_delay_margin>")
add_dependencies(delay_margin_cli_test sdre_delay_margin)

# quadlab on small deterministic campaigns (no DDS).
quad_add_gtest(quadlab_cli_test SRC quadlab_cli_test.cc LABELS process)
target_compile_definitions(quadlab_cli_test PRIVATE QUAD_QUADLAB_BIN="$<TARGET_FILE:quadlab>")
add_dependencies(quadlab_cli_test quadlab)

# quadlab on a CAMPAIGN_REALTIME campaign over real Fast DDS (domain 200; serial: real time).
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(quadlab_realtime_test SRC quadlab_realtime_test.cc LABELS dds RUN_SERIAL)
target_compile_definitions(quadlab_realtime_test PRIVATE
  QUAD_QUADLAB_BIN="$<TARGET_FILE:quadlab>"
  QUAD_SERVICES_BIN_DIR="${PROJECT_BINARY_DIR}/services"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(quadlab_realtime_test quadlab quad_plant quad_controller)
endif()

# DDS-Security: an outsider without a certificate, each role's permissions, bad keystores,
# partitions per vehicle, floods and the admission limit (domains 100-105, 107, 108, 111, 113,
# 114). Lockstep flights and start-up checks: label process
# (no real-time bound).
quad_add_gtest(security_test SRC security_test.cc
               LIBS quad_service_dds quad_sim quad_control quad_config LABELS process)
target_compile_definitions(security_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_HOSTILE_BIN="$<TARGET_FILE:quad_hostile>"
  QUAD_FLOOD_BIN="$<TARGET_FILE:quad_flood>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(security_test quad_plant quad_controller quad_hostile quad_flood quadctl)

# Exclusive ownership of the control topic and a hot standby (domains 213-218; serial: real
# time at 1 kHz).
if(QUAD_BUILD_DDS_TESTS)
quad_add_gtest(ownership_test SRC ownership_test.cc
               LIBS quad_sim quad_control quad_config LABELS dds RUN_SERIAL)
target_compile_definitions(ownership_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(ownership_test quad_plant quad_controller quad_monitor quadctl)
endif()

# The services load the patched Fast DDS (the top CMakeLists.txt, QUAD_FASTDDS_PREFIX).
if(QUAD_FASTDDS_LIB_DIR)
  add_test(NAME fastdds_library
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_library_test.sh ${PROJECT_SOURCE_DIR}
                   ${QUAD_FASTDDS_LIB_DIR} $<TARGET_FILE:quad_plant> $<TARGET_FILE:quad_controller>
                   $<TARGET_FILE:quadctl> $<TARGET_FILE:quad_monitor> $<TARGET_FILE:quad_hostile>)
  set_tests_properties(fastdds_library PROPERTIES LABELS process TIMEOUT 60)
endif()

# Participants that come and go (quadctl, monitors, insiders, a foreign CA) while a secure plant
# and controller fly at 1 kHz (domain 225; serial: real time). Label process: the sanitizer
# stages run it, since the races it looks for are seen by ASan and TSan.
quad_add_gtest(churn_test SRC churn_test.cc LABELS process RUN_SERIAL)
target_compile_definitions(churn_test PRIVATE
  QUAD_PLANT_BIN="$<TARGET_FILE:quad_plant>"
  QUAD_CONTROLLER_BIN="$<TARGET_FILE:quad_controller>"
  QUAD_QUADCTL_BIN="$<TARGET_FILE:quadctl>"
  QUAD_MONITOR_BIN="$<TARGET_FILE:quad_monitor>"
  QUAD_HOSTILE_BIN="$<TARGET_FILE:quad_hostile>"
  QUAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  QUAD_PROFILES_FILE="${PROJECT_SOURCE_DIR}/deploy/dds/quad_qos.xml")
add_dependencies(churn_test quad_plant quad_controller quadctl quad_monitor quad_hostile)
