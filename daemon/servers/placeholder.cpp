// Robot TCP, PLC Modbus and HTTP servers.
