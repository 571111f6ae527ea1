# Integration tests: daemon. The real pickvisiond against real peers: a pymodbus I/O module,
# mbpoll as the PLC, TCP clients, systemd-analyze. One simulated cell is made first (fixture).
set(PV_PYTHON /usr/bin/python3)  # Debian's, where python3-pymodbus is installed
set(cell ${CMAKE_CURRENT_BINARY_DIR}/cell)
add_test(NAME daemon_simulate_cell
  COMMAND ${CMAKE_COMMAND} -E env PV_CELL=${cell}
          sh -c "rm -rf \"$PV_CELL\" && \"$0\" simulate --out \"$PV_CELL\" --scenes 3 --seed 1" $<TARGET_FILE:pickvision>)
set_tests_properties(daemon_simulate_cell PROPERTIES FIXTURES_SETUP daemon_cell LABELS integration TIMEOUT 120)

set(env PV_DAEMON=$<TARGET_FILE:pickvisiond> PV_PICKVISION=$<TARGET_FILE:pickvision> PV_CELL_DIR=${cell}
        PV_PYTHON=${PV_PYTHON})
foreach(t poses plc ur faults reload)
  add_test(NAME daemon_${t}
    COMMAND ${CMAKE_COMMAND} -E env ${env} ${PV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.py)
  set_tests_properties(daemon_${t} PROPERTIES FIXTURES_REQUIRED daemon_cell LABELS integration TIMEOUT 240)
endforeach()

# sd_notify protocol (READY, STATUS, WATCHDOG, STOPPING) on a unix datagram socket the test
# owns; renders a small cell of its own.
add_test(NAME daemon_watchdog
  COMMAND ${CMAKE_COMMAND} -E env ${env} ${PV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_watchdog.py)
set_tests_properties(daemon_watchdog PROPERTIES LABELS integration TIMEOUT 180)

add_test(NAME daemon_systemd_unit
  COMMAND ${CMAKE_COMMAND} -E env PV_DAEMON=$<TARGET_FILE:pickvisiond>
          sh ${CMAKE_CURRENT_SOURCE_DIR}/test_systemd_unit.sh ${PROJECT_BINARY_DIR}/systemd/pickvisiond.service)
set_tests_properties(daemon_systemd_unit PROPERTIES LABELS integration TIMEOUT 60 SKIP_RETURN_CODE 77)
