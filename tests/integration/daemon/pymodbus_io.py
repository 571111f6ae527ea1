#!/usr/bin/python3
"""A projector I/O module played by pymodbus (a Modbus TCP server we did not write).

Usage: pymodbus_io.py --port N   (0 picks a free port)
Prints {"port": N} on stdout once listening, then one {"coil": A, "on": B} line per coil write.
"""
import argparse
import asyncio
import json
import logging
import socket
import sys

from pymodbus.datastore import ModbusSequentialDataBlock, ModbusServerContext, ModbusSlaveContext
from pymodbus.server.async_io import ModbusTcpServer
from pymodbus.transaction import ModbusSocketFramer


class LoggingCoils(ModbusSequentialDataBlock):
    def setValues(self, address, values):  # noqa: N802 (pymodbus API)
        super().setValues(address, values)
        for i, v in enumerate(values if isinstance(values, list) else [values]):
            # pymodbus' zero_mode=False shifts addresses by one: report protocol addresses.
            print(json.dumps({"coil": address - 1 + i, "on": bool(v)}), flush=True)


async def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, default=0)
    args = ap.parse_args()
    logging.disable(logging.CRITICAL)
    if args.port:
        # pymodbus waits forever, silently, on a port it cannot bind: say so and stop.
        probe = socket.socket()
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(("127.0.0.1", args.port))
        except OSError as e:
            sys.exit(f"pymodbus_io: cannot listen on port {args.port}: {e}")
        finally:
            probe.close()
    store = ModbusSlaveContext(co=LoggingCoils(0, [0] * 100), hr=ModbusSequentialDataBlock(0, [0] * 100))
    context = ModbusServerContext(slaves=store, single=True)
    server = ModbusTcpServer(context, ModbusSocketFramer, None, ("127.0.0.1", args.port), allow_reuse_address=True)
    task = asyncio.ensure_future(server.serve_forever())
    await server.serving
    print(json.dumps({"port": server.server.sockets[0].getsockname()[1]}), flush=True)
    await task


if __name__ == "__main__":
    try:
        asyncio.run(main())
    except KeyboardInterrupt:
        sys.exit(0)
