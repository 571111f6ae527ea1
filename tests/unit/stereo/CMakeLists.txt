# Unit tests of stereo.
