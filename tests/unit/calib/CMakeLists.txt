# Unit tests of calib.
