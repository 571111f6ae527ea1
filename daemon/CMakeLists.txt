# pickvisiond: lifecycle, robot TCP server, PLC Modbus server, HTTP status, codecs.
