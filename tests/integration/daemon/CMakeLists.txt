# Integration tests: daemon.
