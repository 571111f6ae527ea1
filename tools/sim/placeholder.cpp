// The cell simulator.
