# Figures of deploy/plot.py (matplotlib). Shell drivers around the real executables; the
# interpreter is Debian's, which python3-matplotlib installs into (deploy/install_deps.sh).
set(QUAD_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with matplotlib, for deploy/plot.py")
set(plots_env "PYTHON=${QUAD_PYTHON}" ${QUAD_TEST_ENV})

add_test(NAME plots_bad_input
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_plots_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(plots_bad_input PROPERTIES LABELS unit ENVIRONMENT "${plots_env}" TIMEOUT 120)

add_test(NAME plots_experiment
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/experiment_plots_test.sh
                 $<TARGET_FILE:sdre_experiment> ${PROJECT_SOURCE_DIR})
set_tests_properties(plots_experiment PROPERTIES LABELS process ENVIRONMENT "${plots_env}"
                     TIMEOUT 300)

# The whole system flown by deploy/run_system.sh (label dds, serial: real time; domain 180).
add_test(NAME plots_run_report
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_report_plots_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(plots_run_report PROPERTIES LABELS dds RUN_SERIAL TRUE
                     ENVIRONMENT "${plots_env}" TIMEOUT 300)

# A synthetic run-log export: failsafe periods, out-of-order states, several vehicles.
add_test(NAME plots_run_report_csv
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_report_csv_plots_test.sh
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(plots_run_report_csv PROPERTIES LABELS unit ENVIRONMENT "${plots_env}"
                     TIMEOUT 120)

# quadlab's cases.csv of a small deterministic campaign (no DDS).
add_test(NAME plots_campaign
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/campaign_plots_test.sh
                 $<TARGET_FILE:quadlab> ${PROJECT_SOURCE_DIR})
set_tests_properties(plots_campaign PROPERTIES LABELS process ENVIRONMENT "${plots_env}"
                     TIMEOUT 300)
