// Projector I/O module client (Modbus TCP).
